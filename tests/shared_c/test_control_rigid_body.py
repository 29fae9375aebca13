"""The cascaded controller + allocation flying an ideal rigid body whose physics is
written here independently (Newton-Euler for one body, integrated with scipy's
rotation algebra). This tests the control law in isolation; the SITL tests with the
full multibody plant and the firmware come with the simulator."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook import params
from aerohook.allocation import Allocator
from aerohook.control import Controller

P = params.default()
D = P.to_dict()
MASS = P.total_mass
G = D["gravity"]


def inertia() -> np.ndarray:
    ctl = Controller(P)
    return np.array(list(ctl.gains.inertia)).reshape(3, 3)


def fly(ctl: Controller, al: Allocator, seconds: float, p_sp, yaw=0.0, q0=None, dt=0.002):
    """Rigid body with rotor thrusts from the allocator; returns the time history."""
    J = inertia()
    J_inv = np.linalg.inv(J)
    r = Rotation.identity() if q0 is None else Rotation.from_quat(np.roll(q0, -1))
    p, v, w = np.zeros(3), np.zeros(3), np.zeros(3)
    hist = []
    sat = False
    for k in range(int(round(seconds / dt))):
        q = np.roll(r.as_quat(), 1)
        thrust, q_des = ctl.position(p_sp, p, v, q, dt, yaw=yaw, saturated=sat)
        tau = ctl.attitude(q, q_des, w, dt, saturated=sat)
        res = al.solve(thrust, tau)
        sat = res.roll_pitch_reduced
        t_act, tau_act = res.achieved[0], res.achieved[1:]
        # semi-implicit Euler on the independent rigid-body model
        acc = r.apply([0.0, 0.0, t_act]) / MASS + np.array([0.0, 0.0, -G])
        v = v + acc * dt
        p = p + v * dt
        w = w + J_inv @ (tau_act - np.cross(w, J @ w)) * dt
        r = r * Rotation.from_rotvec(w * dt)
        hist.append((k * dt, *p, *v, *np.roll(r.as_quat(), 1), *w))
    return np.array(hist)


def angle_between(q1, q2) -> float:
    r = Rotation.from_quat(np.roll(q1, -1)).inv() * Rotation.from_quat(np.roll(q2, -1))
    return float(np.linalg.norm(r.as_rotvec()))


def test_attitude_recovers_from_170_degrees_without_singularity():
    ctl, al = Controller(P), Allocator(P)
    J = inertia()
    for axis in ([1, 0, 0], [0.3, -0.8, 0.5], [0, 0, 1]):
        ctl.reset()
        axis = np.asarray(axis, float) / np.linalg.norm(axis)
        q = np.roll(Rotation.from_rotvec(np.deg2rad(170) * axis).as_quat(), 1)
        r, w = Rotation.from_quat(np.roll(q, -1)), np.zeros(3)
        q_des = np.array([1.0, 0, 0, 0])
        dt = 0.002
        for _ in range(1500):
            qn = np.roll(r.as_quat(), 1)
            tau = ctl.attitude(qn, q_des, w, dt)
            res = al.solve(MASS * G, tau)
            w = w + np.linalg.solve(J, res.achieved[1:] - np.cross(w, J @ w)) * dt
            r = r * Rotation.from_rotvec(w * dt)
            assert np.all(np.isfinite(w))
        assert angle_between(np.roll(r.as_quat(), 1), q_des) < np.deg2rad(1.0)


def test_attitude_error_takes_the_short_way():
    ctl = Controller(P)
    q = np.array([1.0, 0, 0, 0])
    q_des = np.roll(Rotation.from_rotvec([0, 0, np.deg2rad(-120)]).as_quat(), 1)
    tau_a = ctl.attitude(q, q_des, np.zeros(3), 0.002)
    tau_b = ctl.attitude(q, -q_des, np.zeros(3), 0.002)   # same rotation, other sign
    assert tau_a[2] < 0 and tau_b[2] < 0


def test_hover_holds_position():
    h = fly(Controller(P), Allocator(P), 3.0, [0.0, 0.0, 0.0])
    assert np.max(np.abs(h[:, 1:4])) < 1e-3


def test_one_metre_step_settles_within_3_s_with_under_10_percent_overshoot():
    h = fly(Controller(P), Allocator(P), 6.0, [1.0, 0.0, 0.0])
    t, x = h[:, 0], h[:, 1]
    overshoot = (x.max() - 1.0) / 1.0
    outside = np.nonzero(np.abs(x - 1.0) > 0.05)[0]
    settle = t[outside[-1]] if outside.size else 0.0
    assert overshoot < 0.10, overshoot
    assert settle < 3.0, settle
    assert np.max(np.abs(h[:, 3])) < 0.05   # altitude held through the manoeuvre


def test_yaw_setpoint_is_tracked():
    h = fly(Controller(P), Allocator(P), 4.0, [0.0, 0.0, 0.0], yaw=np.deg2rad(90))
    q_end = h[-1, 7:11]
    yaw = Rotation.from_quat(np.roll(q_end, -1)).as_euler("ZYX")[0]
    assert yaw == pytest.approx(np.pi / 2, abs=np.deg2rad(2))


def test_integrators_freeze_while_saturated():
    ctl = Controller(P)
    for _ in range(100):
        ctl.attitude([1, 0, 0, 0], [0.9, 0.43589, 0, 0], np.zeros(3), 0.002, saturated=True)
        ctl.position([5, 0, 0], np.zeros(3), np.zeros(3), [1, 0, 0, 0], 0.002, saturated=True)
    assert np.all(ctl.integrators["rate"] == 0) and np.all(ctl.integrators["velocity"] == 0)
    for _ in range(100):
        ctl.attitude([1, 0, 0, 0], [0.9, 0.43589, 0, 0], np.zeros(3), 0.002)
    assert ctl.integrators["rate"][0] > 0


def test_nan_state_is_rejected():
    with pytest.raises(Exception, match="NaN"):
        Controller(P).attitude([np.nan, 0, 0, 0], [1, 0, 0, 0], np.zeros(3), 0.002)
