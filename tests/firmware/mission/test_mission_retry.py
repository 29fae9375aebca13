"""The mission's second chances (firmware/src/mission/, through build/host/libah_fw.so)
against the scripted vehicle of test_mission.py: a lift that ends at the carry altitude
without the load stows the hook there, 0.6 m above the loop, and flies the approach
again; only after catch_retries of those is the pallet "not caught". And Release swings
the hook out of the loop only once the base is down at its set-down height: a vehicle
that rises after the set-down (the lighter vehicle on the same thrust) keeps the hook in
the loop until it has sunk back. Expectations from the description's geometry and the
config, not from recorded runs."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("aerohook.fw.mission")
from aerohook.fw.mission import default_description  # noqa: E402

from helpers.mission_vehicle import DESC, HAPPY, PICK_Z, PLACE_Z, Vehicle, fly, phases, started  # noqa: E402

CATCH_RETRIES = 2   # Config::catch_retries (not in the C mirror of the config)


def lifts(log) -> list[int]:
    """Indices where a Lift begins."""
    return [i for i in range(1, len(log)) if log[i][1].phase == "lift" and log[i - 1][1].phase != "lift"]


def test_a_missed_catch_is_flown_again_and_the_second_catch_carries():
    """The hook misses on the first lift and takes the loop on the second: one extra
    round (stow at the top, over the pallet, down, hook down, lift), then the mission
    carries, places and lands as usual."""
    n = {"lifts": 0, "phase": "idle"}

    def second_time(v: Vehicle, phase: str) -> float:
        if phase == "lift" and n["phase"] != "lift":
            n["lifts"] += 1
        n["phase"] = phase
        if phase == "lift" and n["lifts"] >= 2 and v.pos[2] > PICK_Z + 0.05:
            return DESC["pallet_mass"]
        return v.natural_hook(v, phase) if phase != "lift" else v.load

    v = Vehicle(hook=second_time)
    m = started(v)
    log = fly(m, v, 300.0, until=lambda o: o.phase == "done")
    seq = phases(log)
    assert seq == HAPPY[:5] + ["fly_to_pallet", "descend", "lower_hook"] + HAPPY[4:]
    assert log[-1][1].success and log[-1][1].abort == "none"
    # between the lifts: the hook stowed at the carry altitude before the vehicle moved down
    i_fly = [i for i in range(1, len(log)) if log[i][1].phase == "fly_to_pallet"][-1]
    o = log[i_fly][1]
    assert np.allclose(o.joints, [0.0, default_description()["stow_angle"]])
    assert o.position[2] == pytest.approx(DESC["carry_alt"])
    assert abs(log[i_fly][3][1] - default_description()["stow_angle"]) < 0.05   # the arm is there, not on its way


def test_not_caught_only_after_every_retry():
    v = Vehicle(hook=lambda v, ph: 0.0)
    m = started(v)
    log = fly(m, v, 400.0, until=lambda o: o.phase == "abort_hold")
    assert log[-1][1].abort == "not_caught"
    assert len(lifts(log)) == 1 + CATCH_RETRIES
    assert phases(log).count("fly_to_pallet") == 1 + CATCH_RETRIES


def test_release_waits_for_the_base_to_sink_back_to_the_set_down_height():
    """After the set-down the vehicle floats 2.5 cm above the place height for 1.5 s:
    the hook stays in the loop (joint 2 at 0) until the base is back within 1 cm."""
    v = Vehicle()
    m = started(v)
    fly(m, v, 300.0, until=lambda o: o.phase == "release")
    t_release = v.t_us
    log = []
    while m.phase == "release" and v.t_us - t_release < 20e6:
        v.t_us += 2000
        high = v.t_us - t_release < 1.5e6
        pos = v.pos + np.array([0.0, 0.0, 0.025 if high else 0.0])
        o = m.step(v.t_us, pos, np.zeros(3), v.joints, thrust_z=v.mass * 9.80665)
        v.joints = v.joints + (o.joints - v.joints) * 0.002 / 0.05
        log.append((v.t_us - t_release, o.joints[1], pos[2]))
    assert m.phase == "return"
    swing = next(t for t, j, _ in log if j > 1e-6)
    assert swing >= 1.5e6          # not while the base was 2.5 cm high
    assert swing < 1.5e6 + 1.0e6   # but soon after it came down (release_dwell)
    assert all(abs(z - PLACE_Z) < 0.01 for t, _, z in log if t >= swing)
