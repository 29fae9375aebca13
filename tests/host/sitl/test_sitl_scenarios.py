"""The flight scenarios' acceptance figures with the whole firmware in the loop (SITL).

Each flight (aerohook.sim.sitl_scenarios) takes off from the ground: the firmware's
drivers read the chip simulators, its estimator fuses the IMU / magnetometer /
barometer / camera, its UAM controller drives the simulated ESCs and XH430s; every
figure is measured on the World's truth against the setpoint. Thresholds are the
issue's: hover RMS < 3 cm and yaw error < 2 deg over 30 s with sensor noise and
camera dropouts; 1 m step settles (5 cm) within 3 s with < 10 % overshoot; arm sweep
base error < 5 cm with the feed-forward; pick-and-place Monte Carlo with the World's
masses, inertias and k_t perturbed +-10 % (the firmware keeps its nominal model)
>= 95 % success, no crash, every failure with a cause.

The Monte Carlo count is AEROHOOK_SITL_MC_RUNS (default 32, about 4 s wall each at 12x real time).
"""
from __future__ import annotations

import math
import os

import numpy as np
import pytest
from scipy import stats

from aerohook import params as _params
from aerohook.sim import sitl_scenarios as S
from aerohook.sim.sitl import Sitl, SitlConfig

MC_RUNS = int(os.environ.get("AEROHOOK_SITL_MC_RUNS", "32"))


@pytest.fixture(scope="module", autouse=True)
def _fwlib(make_target):
    make_target("fwlib")


# ---- the new SitlConfig options ------------------------------------------------------

@pytest.mark.parametrize("kw", [{"camera_p_drop": float("nan")}, {"camera_p_drop": 1.5}, {"camera_p_flip": -0.1},
                                {"feedforward": 4}, {"feedforward": -1}, {"feedforward": 1.0}])
def test_bad_options_are_refused(kw):
    with pytest.raises(ValueError):
        Sitl(SitlConfig(**kw))


def test_feedforward_switch_reaches_the_firmware():
    s = Sitl(SitlConfig(feedforward=S.FF_JOINT))
    assert s.lib.ah_app_set_feedforward(S.FF_JOINT) == S.FF_JOINT
    assert s.lib.ah_app_set_feedforward(S.FF_BASE | S.FF_JOINT) == S.FF_BASE | S.FF_JOINT
    assert s.lib.ah_app_set_feedforward(0xFF) == S.FF_BASE | S.FF_JOINT  # unknown bits are dropped


def test_world_flies_the_given_plant_not_the_firmwares():
    d = _params.default().to_dict()
    d["rotors"]["k_t"] *= 0.9
    for b in d["bodies"]:
        b["mass"] *= 1.1
    s = Sitl(SitlConfig(plant_params=_params.Params.from_dict(d)))
    assert s.world.params.to_dict()["rotors"]["k_t"] == pytest.approx(0.9 * _params.default().to_dict()["rotors"]["k_t"])
    assert s.world.params.total_mass == pytest.approx(1.1 * _params.default().total_mass)


def test_flipped_camera_frames_are_outliers_the_firmware_rejects():
    # on the ground, disarmed: 30 % of the frames flipped by the marker camera model
    s = Sitl(SitlConfig(seed=3, camera_p_flip=0.3))
    s.run_for(4.0)
    d = s.diag()
    flipped = s.camera_frames["flipped"]
    assert flipped > 10
    assert d["est_gated"] >= 0.8 * flipped          # the estimator's gate caught them
    assert np.linalg.norm(d["xi"][0:3] - s.truth.xi[0:3]) < 0.05


# ---- acceptance figures ---------------------------------------------------------------

@pytest.fixture(scope="module")
def hover_result():
    return S.hover(30.0, seed=0, p_drop=0.10, p_flip=0.10)


def test_hover_30s_with_noise_and_camera_faults(hover_result):
    r = hover_result
    assert r["armed_throughout"] and r["failsafe"] == 0
    assert r["position_rms_m"] < 0.03, r
    assert r["yaw_err_max_deg"] < 2.0, r
    # the faults were really on: 10 % of the frames lost (binomial, two-sided 1e-4), the rest fused
    cf = r["camera_frames"]
    n = cf["sent"] + cf["dropped"]
    lo, hi = stats.binom.ppf([5e-5, 1 - 5e-5], n, 0.10)
    assert lo <= cf["dropped"] <= hi, cf
    # the thesis's fault: ~10 % of the frames z-flipped; each is gated, none lands the vehicle
    assert cf["flipped"] >= 0.05 * cf["sent"], cf
    assert r["estimator_gated"] >= 0.8 * cf["flipped"], r
    assert r["camera_updates"] >= 0.95 * (cf["sent"] - cf["flipped"])


def test_one_metre_step_settles_in_3s_with_under_10_percent_overshoot():
    r = S.step(1.0, seed=0)
    assert r["armed_throughout"]
    assert r["overshoot"] < 0.10, r
    assert r["settling_s"] < 3.0, r
    assert r["final_error_m"] < 0.05


def test_arm_sweep_keeps_the_base_within_5cm_with_feedforward():
    r = S.arm_sweep(14.0, seed=0)  # motion-capture pose source; the marker camera's figures beside it
    assert r["pose_source"] == "mocap"
    for key in ("ff", "no_ff"):
        assert r[f"armed_throughout_{key}"]
        lo1, hi1 = r[f"joint1_range_deg_{key}"]
        lo2, hi2 = r[f"joint2_range_deg_{key}"]
        assert lo1 < -85.0 and hi1 > 85.0 and lo2 < -55.0 and hi2 > 55.0, r  # the sweep really happened
        # the joints follow the firmware's 1 rad/s trajectory: no catching up at twice the speed
        # (the goal currents carry the controller's friction compensation), overshoot < 3 deg
        assert max(r[f"joint_rate_max_{key}"]) < 1.3, r
        assert hi1 < 93.0 and lo1 > -93.0 and hi2 < 63.0 and lo2 > -63.0, r
    assert r["base_err_max_ff_m"] < 0.05 and r["base_err_max_ff_camera_m"] < 0.05, r
    # the figure: at least 2x worse without the base feed-forward
    assert r["ratio_no_ff_over_ff"] >= 2.0, r
    # and why it needs a pose source better than the estimator's own hover error: with the
    # arm held still both flights sit at the same floor, the sweep adds little to it with
    # the feed-forward and several times it without
    assert r["base_err_max_ff_m"] < 1.5 * r["base_err_max_still_ff_m"], r
    assert r["base_err_max_no_ff_m"] > 2.0 * r["base_err_max_still_no_ff_m"], r
    # on the 30 Hz marker camera the feed-forward still helps
    assert r["base_err_max_no_ff_camera_m"] > 1.2 * r["base_err_max_ff_camera_m"], r


def test_pick_and_place_monte_carlo_on_a_perturbed_plant():
    r = S.pick_and_place(MC_RUNS, seed=0)
    assert r["crashes"] == 0 and r["pallet_strikes"] == 0, r["failures"]
    assert r["successes"] >= math.ceil(0.95 * MC_RUNS), r["failures"]
    assert all(f["cause"] for f in r["failures"])
    # the plant really was perturbed, within +-10 %
    factors = np.array([[f["k_t"], *f["mass"], *f["inertia"]] for f in r["plant_factors"]])
    assert factors.shape[0] == MC_RUNS
    assert np.all((factors >= 0.9) & (factors <= 1.1))
    assert np.abs(factors - 1.0).max() > 0.05
    assert r["place_error_max_m"] < 0.10


def test_cli_runs_a_scenario_with_the_firmware_in_the_loop(tmp_path):
    import json
    import subprocess
    import sys
    from pathlib import Path

    exe = str(Path(sys.executable).parent / "aerohook")
    out = subprocess.run([exe, "sim", "--scenario", "step", "--sitl", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["sitl"] and s["firmware_in_the_loop"] and s["scenario"] == "step"
    assert s["overshoot"] < 0.10 and s["settling_s"] < 3.0


def test_compiled_spans_fly_the_scenario_of_the_step_by_step_loop():
    """A scenario phase (a yawed hover with the arm moving) flown in compiled spans and one
    step at a time: the same 100 Hz record bit for bit."""
    def phase(t: float):
        return (0.2 * t, 0.0, 1.0), 0.3 * t, (0.5 * math.sin(t), 0.2)

    cfg = SitlConfig(seed=5)
    _, a, _ = S._fly(cfg, 1.0, phase, takeoff_yaw=0.1, settle=0.5)
    _, b, _ = S._fly(cfg, 1.0, phase, takeoff_yaw=0.1, settle=0.5, spans=False)
    assert a.keys() == b.keys() and len(a["t"]) == 100
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    assert a["armed"].all() and abs(a["p"][-1][0] - 0.2) < 0.15  # flying the phase, not parked
