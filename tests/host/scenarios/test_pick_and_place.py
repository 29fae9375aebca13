"""Pick-and-place Monte Carlo (issue 8 Done-when): the firmware's mission
(build/host/libah_fw.so) flies the manipulator-aware controller on a World whose
plant has +-10 % on every body's mass and inertia, on k_t (and the pallet's mass),
the controller keeping the nominal parameters; the pallet lies at a random point
within 0.2 m of the nominal. A run succeeds when the World (truth, not the
mission's own belief) shows the pallet caught, lifted, set down and released
within 10 cm of the target, and the mission landed home; none may crash.

Counts: AEROHOOK_MC_RUNS (default 100) on the true state, AEROHOOK_MC_EST_RUNS
(default 8) with the UKF and sensor models in the loop."""
from __future__ import annotations

import math
import os

import numpy as np
import pytest

pytest.importorskip("aerohook.fw.mission")
from aerohook.sim.closed_loop import run_mission  # noqa: E402
from aerohook.sim.scenarios_flight import pick_and_place  # noqa: E402

RUNS = int(os.environ.get("AEROHOOK_MC_RUNS", "100"))
EST_RUNS = int(os.environ.get("AEROHOOK_MC_EST_RUNS", "8"))
PLACE = np.array([0.0, 1.0, 0.0])
NOMINAL = np.array([1.0, 0.0, 0.0])


def check_truth(res) -> None:
    """Re-derive the outcome from the recorded World truth."""
    r = res.run
    carried = r.pallet_carried > 0
    assert carried.any(), res.cause
    assert r.pallet_pos[carried, 2].max() > 0.3            # really lifted off the ground
    assert not carried[-1]                                  # let go at the end
    assert abs(r.pallet_pos[-1, 2]) < 1e-9                  # resting on the ground
    assert np.hypot(*(r.pallet_pos[-1, :2] - PLACE[:2])) < 0.10
    first_carry = int(np.argmax(carried))
    assert np.linalg.norm(r.pallet_pos[0, :2] - NOMINAL[:2]) <= 0.2 + 1e-9   # where it was put
    assert np.allclose(r.pallet_pos[first_carry - 1, :2], r.pallet_pos[0, :2])   # untouched until caught
    assert np.hypot(*(r.xi[-1, :2])) < 0.05 and r.xi[-1, 2] < 0.4              # landed home


def summary(results) -> str:
    return "\n".join(f"seed {i}: {res.cause}  factors {res.factors}" for i, res in results if not res.success)


def test_monte_carlo_pick_and_place_on_the_true_state():
    results = [(s, run_mission(s)) for s in range(RUNS)]
    ok = [res for _, res in results if res.success]
    print(f"\npick-and-place MC: {len(ok)}/{RUNS} succeeded; failures:\n{summary(results) or '  none'}")
    assert not [s for s, res in results if res.crashed], summary(results)
    assert len(ok) >= math.ceil(0.95 * RUNS), summary(results)
    for res in ok:
        check_truth(res)
    # the Monte Carlo really spread the plant and the pallet
    f = np.array([[*res.factors["mass"], *res.factors["inertia"], res.factors["k_t"]] for _, res in results])
    assert np.all(np.abs(f - 1.0) <= 0.10) and (f.min() < 0.93 or RUNS < 5) and (f.max() > 1.07 or RUNS < 5)
    off = np.array([res.factors["pallet_offset"] for _, res in results])
    assert np.all(np.hypot(off[:, 0], off[:, 1]) <= 0.2 + 1e-12)
    assert RUNS < 5 or np.hypot(off[:, 0], off[:, 1]).max() > 0.15


def test_monte_carlo_with_the_estimator_in_the_loop():
    """The controller and the mission on the UKF's estimate (IMU, encoders, baro,
    mag, camera; the load inferred without an acceleration estimate)."""
    results = [(s, run_mission(10_000 + s, estimator=True)) for s in range(EST_RUNS)]
    ok = [res for _, res in results if res.success]
    print(f"\nwith the estimator: {len(ok)}/{EST_RUNS}; failures:\n{summary(results) or '  none'}")
    assert not [s for s, res in results if res.crashed], summary(results)
    assert len(ok) >= math.ceil(0.95 * EST_RUNS), summary(results)
    for res in ok:
        check_truth(res)


def test_a_misplaced_pallet_is_a_listed_failure_not_a_crash():
    """Told the pallet is 6 cm off across the loop's plane (the loop is 4 cm thick):
    the hook misses, the mission gives up at the carry altitude and lands; the run
    is reported as not caught."""
    res = run_mission(3, perturb=0.0, pallet_offset=0.0,
                      description={"pallet": [NOMINAL[0], NOMINAL[1] + 0.06, 0.0]})
    assert not res.success and not res.crashed and not res.caught
    assert "not caught" in res.cause and res.abort == "not_caught" and res.final_phase == "done"


def test_summary_counts_what_the_runs_say():
    s = pick_and_place(3, seed=500)
    runs = [run_mission(500 + i) for i in range(3)]
    assert s["successes"] == sum(r.success for r in runs) and s["runs"] == 3
    assert s["place_error_max_m"] == pytest.approx(max(r.place_error for r in runs if r.placed))
    assert s["pass"] == (s["successes"] == 3)


@pytest.mark.parametrize("fault", ["link", "estimator"])
def test_fault_while_carrying_holds_then_lands_without_dropping_the_pallet(fault):
    """The link (or the estimator's health flag) goes 1 s into the carry: the mission
    holds, then sets the pallet down where it is; the pallet stays on the hook until it
    rests on the ground, nothing crashes; the vehicle lands beside it (link: unhooked and
    moved clear_radius away) or, not trusting its estimate, where it is (estimator)."""
    seen: dict[str, float] = {}

    def events(t, mis):
        if mis.phase == "carry" and "carry" not in seen:
            seen["carry"] = t

    def health(t):
        bad = "carry" in seen and t > seen["carry"] + 1.0
        return (not bad, True) if fault == "estimator" else (True, not bad)

    res = run_mission(21, events=events, health=health)
    r = res.run
    cause = "link_loss" if fault == "link" else "estimator_fault"
    assert res.abort == cause and res.final_phase == "done" and not res.crashed and res.caught
    i_abort = int(np.argmax(r.phase == 12))              # abort_hold
    assert r.pallet_carried[i_abort] and r.pallet_pos[i_abort, 2] > 0.3
    after = slice(i_abort, None)
    # never let go above the ground: whenever it is not carried after the abort it rests on the floor
    free = r.pallet_carried[after] == 0
    assert free.any() and np.all(np.abs(r.pallet_pos[after][free, 2]) < 1e-9)
    # set down, not dropped: the pallet's descent is the vehicle's landing speed
    dz = np.diff(r.pallet_pos[after, 2]) / np.diff(r.t[after])
    assert dz.min() > -1.0
    moved = np.linalg.norm(r.xi[-1, :2] - r.xi[i_abort, :2])
    if fault == "link":
        pal = r.pallet_pos[-1, :2]
        assert np.linalg.norm(pal - r.xi[i_abort, :2]) < 0.2        # set down where the fault struck
        assert 0.12 + 0.125 < np.linalg.norm(r.xi[-1, :2] - pal) < 0.6 and moved < 0.6   # landed beside it
    else:
        assert moved < 0.2
    assert r.xi[-1, 2] < 0.4
