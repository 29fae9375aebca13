"""IMU continuity with the firmware in the loop (SITL, seed 0), judged on the World's truth:

- a 0.05 rad/s gyro-bias step (norm; along (1, 1, 1)) 4 s into a 1 m hover, what an IMU
  change or a thermal shock does: no failsafe, no crash, the estimator's attitude error
  bounded, its position covariance never opened (before: the relock re-opened it to 1 m
  and the mission aborted);
- the primary IMU (LSM6DSOX) frozen 3 s into the hover while the MPU6050 lives: the hub
  fails over within 0.1 s, the estimate carries on (only the bias states re-opened), no
  failsafe, the hover holds (before: the stuck-sensor failsafe's levelled descent);
- both IMUs and the camera lost 5 s after take-off: the levelled descent flies on the
  attitude dead-reckoned from the last estimate with the hover trim, stays level,
  touches down below 1 m/s and disarms (before: it tipped over within about 2 s).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from aerohook.sim import perturbations
from aerohook.sim.sitl import Sitl, SitlConfig
from aerohook.sim.sitl_faults import FaultSpec
from aerohook.sim.sitl_flight import FlightPlan, fly


@pytest.fixture(scope="module", autouse=True)
def _fwlib(make_target):
    make_target("fwlib")


def _angle_deg(qa, qb) -> float:
    d = abs(float(np.dot(qa, qb))) / (np.linalg.norm(qa) * np.linalg.norm(qb))
    return math.degrees(2.0 * math.acos(min(1.0, d)))


def _tilt_deg(q) -> float:
    w, x, y, z = q
    r22 = (w * w - x * x - y * y + z * z) / (w * w + x * x + y * y + z * z)
    return math.degrees(math.acos(max(-1.0, min(1.0, r22))))


def test_gyro_bias_step_mid_hover_keeps_attitude_and_position_confidence():
    sitl = Sitl(SitlConfig(seed=0, start_on_ground=False))
    step = perturbations.gyro_bias_step(0.05, 4.0)
    worst = {"att_err": 0.0, "pos_std": 0.0, "tilt": 0.0}

    def each(s: Sitl) -> None:
        step(s)
        if s.t_us >= 4_000_000 and s.t_us % 10_000 == 0:
            d = s.diag()
            worst["att_err"] = max(worst["att_err"], _angle_deg(d["xi"][3:7], s.truth.xi[3:7]))
            worst["pos_std"] = max(worst["pos_std"], float(d["pos_std"].max()))
            worst["tilt"] = max(worst["tilt"], _tilt_deg(s.truth.xi[3:7]))

    s = fly(sitl, 10.0, FlightPlan(), each_step=each)
    assert not s["failsafes"] and not s["disarmed"]
    assert worst["tilt"] < 15.0 and worst["att_err"] < 5.0, worst
    assert worst["pos_std"] < 0.05, worst  # the mission's health limit is 0.1 m
    # the bias was learnt: 6 s later the estimate is back on the truth
    d = sitl.diag()
    assert _angle_deg(d["xi"][3:7], sitl.truth.xi[3:7]) < 1.0
    assert np.hypot(*(sitl.truth.xi[0:2])) < 0.1


def test_stuck_primary_imu_fails_over_to_the_other_and_the_hover_holds():
    sitl = Sitl(SitlConfig(seed=0, start_on_ground=False))
    seen = {"switch_t": None, "tilt": 0.0}

    def each(s: Sitl) -> None:
        if s.t_us == 3_000_000:
            perturbations.imu_primary_stuck(s)
        if s.t_us >= 3_000_000 and s.t_us % 5_000 == 0:
            d = s.diag()
            if seen["switch_t"] is None and d["imu_source"] == 2:
                seen["switch_t"] = s.t_us * 1e-6
            seen["tilt"] = max(seen["tilt"], _tilt_deg(s.truth.xi[3:7]))

    s = fly(sitl, 6.0, FlightPlan(), each_step=each)
    d = sitl.diag()
    assert seen["switch_t"] is not None and seen["switch_t"] - 3.0 <= 0.1, seen
    assert d["lsm_stuck"] and d["imu_source"] == 2 and d["imu_switches"] == 1
    assert not s["failsafes"] and not s["disarmed"]
    assert seen["tilt"] < 3.0
    assert np.hypot(*(sitl.truth.xi[0:2])) < 0.05 and sitl.truth.xi[2] == pytest.approx(1.0, abs=0.05)
    assert np.all(d["pos_std"] < 0.02)


def test_both_imus_and_camera_lost_descend_level_and_touch_down_softly():
    sitl = Sitl(SitlConfig(seed=0, start_on_ground=True))
    track = {"tilt": 0.0, "touchdown": None}

    def each(s: Sitl) -> None:
        tr = s.truth
        if s.t_us >= 5_000_000:
            track["tilt"] = max(track["tilt"], _tilt_deg(tr.xi[3:7]))
            if track["touchdown"] is None and bool(np.any(tr.foot_contact)):
                track["touchdown"] = -float(tr.nu[2])

    s = fly(sitl, 9.0, FlightPlan(fault_kinds=[FaultSpec(5.0, "imu_lost"), FaultSpec(5.0, "camera_lost")]),
            each_step=each)
    assert [e["action"] for e in s["failsafes"]][:1] == ["level_descent"]
    assert track["tilt"] < 10.0, track
    assert track["touchdown"] is not None and track["touchdown"] < 1.0, track
    assert s["disarmed"] and bool(sitl.truth.foot_contact.all())
