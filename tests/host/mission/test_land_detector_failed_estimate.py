"""LAND on an estimate that has failed high: the camera (the companion's frames, sent
here by the test) drifts 0.7 m downwards over 10 s in hover, slowly enough that the
estimator follows it, so the firmware believes it is 0.7 m lower than it is. Then LAND
(MAV_CMD_NAV_LAND) while it still drifts. With the estimate's "near the arming height" as touchdown the
rotors went to idle 0.7 m up; with the estimator-independent land detector (collective
low, still) they idle only on the ground. Judged on the World's truth: the vehicle is
on its feet when it disarms, and its first touch of the ground is slower than 1 m/s
(the project's crash limit)."""
from __future__ import annotations

import pytest

FEET_BELOW_COM = 0.33   # params.toml [landing_gear] feet z
DRIFT_M, DRIFT_FROM, DRIFT_S, LAND_AT, END = 0.7, 4.5, 10.0, 12.0, 26.0
ARM_AT, CLIMB = 1.0, 0.5
MAV_CMD_NAV_LAND = 21


@pytest.fixture(scope="module", autouse=True)
def fwlib(make_target):
    make_target("fwlib")


def test_a_drifted_estimate_never_disarms_in_the_air():
    from aerohook.sim.sitl import LINK_COMPANION, LINK_USB, Sitl, SitlConfig, _camera_pose_ned

    sitl = Sitl(SitlConfig(seed=3, camera_hz=0.0))  # the test is the camera
    z0 = float(sitl.truth.xi[2])
    last_sp = None
    cov = [float("nan")] + [0.0] * 20
    dt = sitl.cfg.dt_us * 1e-6
    armed_heights, first_touch, landed_sent = [], None, False
    for k in range(int(END / dt)):
        t = k * dt
        tr = sitl.truth
        if sitl.t_us % 33000 == 0:
            drift = DRIFT_M * min(1.0, max(0.0, (t - DRIFT_FROM) / DRIFT_S))
            p = (float(tr.xi[0]), float(tr.xi[1]), float(tr.xi[2]) - drift)
            p_ned, rpy = _camera_pose_ned(p, tuple(float(v) for v in tr.xi[3:7]))
            m = sitl.pi.vision_position_estimate_encode(sitl.t_us, *p_ned, *rpy, cov, 0)
            sitl.send(LINK_COMPANION, m.pack(sitl.pi))
        if t >= LAND_AT and not landed_sent:
            m = sitl.gcs.command_long_encode(1, 1, MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0)
            sitl.send(LINK_USB, m.pack(sitl.gcs))
            landed_sent = True
            believed_low_by = float(tr.xi[2]) - float(sitl.diag_brief()["xi"][2])
        if k == int(ARM_AT / dt):
            sitl.arm(True)
        sp = round(min(1.0, z0 + CLIMB * max(0.0, t - ARM_AT)), 3)
        if sp != last_sp and t < LAND_AT:
            sitl.set_setpoint([0.0, 0.0, sp])
            last_sp = sp
        tr = sitl.step()
        if k % 10 == 0 and sitl.diag_brief()["armed"]:
            armed_heights.append(float(tr.xi[2]))
        if first_touch is None and t > LAND_AT and bool(tr.foot_contact.any()):
            first_touch = float(abs(tr.nu[2]))
    d = sitl.diag()
    assert not d["armed"], "LAND never disarmed"
    assert first_touch is not None and first_touch < 1.0, first_touch
    # disarmed on its feet (CoM at the feet's height), not in the air
    assert float(sitl.truth.xi[2]) == pytest.approx(FEET_BELOW_COM, abs=0.05)
    assert max(armed_heights) > 1.5        # the drift did lift it: the firmware believed 0.7 m less
    assert believed_low_by > 0.4           # when LAND began
