"""The pure safety modules of the firmware (firmware/src/safety) one call at a time:
the stuck / lost IMU monitor, the estimator-independent land detector (a still hover
is never "landed": no disarm above the ground) and the levelled descent's throttle
ramp against eq 3.23 / 3.24 (thrust = k_t (k_r u)^2, so u = u_hover sqrt(T/W))."""
from __future__ import annotations

import math

import pytest

G0 = 9.80665


@pytest.fixture(scope="module")
def lib(make_target):
    make_target("fwlib")
    from aerohook.fw import fwlib
    ffi, lib = fwlib.load(fwlib.header_cdef("safety_api.h"))
    sizes = ffi.new("ah_safety_sizes_t *")
    lib.ah_safety_sizes(sizes)
    return ffi, lib, sizes


MON_CFG = [20000, 50000, math.radians(300), math.radians(65), 300000]


def test_identical_samples_are_stuck_after_the_window_and_one_lsb_clears_it(lib):
    ffi, l, sz = lib
    m = ffi.new("uint8_t[]", sz.monitor)
    l.ah_safety_monitor_reset(m, 0)
    cfg = ffi.new("double[5]", MON_CFG)
    g, a = ffi.new("double[3]", [0.01, -0.02, 0.003]), ffi.new("double[3]", [0.1, 0.0, 9.8])
    bits = [l.ah_safety_monitor_imu(m, cfg, t, 1, g, a) for t in range(1000, 52_000, 1000)]
    assert all(b & 2 == 0 for b in bits[:-2]) and bits[-1] & 2  # 50 ms of identical samples
    a[2] = 9.8 + 1e-9  # one LSB of difference: alive
    assert l.ah_safety_monitor_imu(m, cfg, 53_000, 1, g, a) & 2 == 0


def test_no_sample_for_the_timeout_is_imu_lost_and_a_fast_spin_an_attitude_limit(lib):
    ffi, l, sz = lib
    m = ffi.new("uint8_t[]", sz.monitor)
    l.ah_safety_monitor_reset(m, 0)
    cfg = ffi.new("double[5]", MON_CFG)
    g, a = ffi.new("double[3]", [0.0, 0.0, 0.0]), ffi.new("double[3]", [0.0, 0.0, 9.8])
    l.ah_safety_monitor_imu(m, cfg, 1000, 1, g, a)
    assert l.ah_safety_monitor_imu(m, cfg, 20_999, 0, g, a) & 1 == 0
    assert l.ah_safety_monitor_imu(m, cfg, 21_000, 0, g, a) & 1
    g[0] = math.radians(301)
    assert l.ah_safety_monitor_imu(m, cfg, 22_000, 1, g, a) & 4


def land_in(ffi, **kw):
    i = ffi.new("ah_safety_land_in_t *")
    i.still_s, i.dt, i.armed, i.cam_age_s = 0.5, 0.002, 1, 0.0
    i.accel = [0.0, 0.0, G0]
    for k, v in kw.items():
        setattr(i, k, v)
    return i


def test_a_still_hover_is_flying_and_a_stopped_descent_lands(lib):
    ffi, l, sz = lib
    d = ffi.new("uint8_t[]", sz.land)
    l.ah_safety_land_reset(d)
    vz = ffi.new("double *")
    i = land_in(ffi, thrust_frac=1.0)
    bits = [l.ah_safety_land_update(d, i, vz) for _ in range(200)]  # 0.4 s at hover thrust: takeoff
    assert bits[-1] & 1 == 0
    # 20 s of a perfectly still hover at hover thrust (camera height constant, IMU quiet)
    z, t = 1.0, 0.0
    for k in range(10_000):
        i.cam_fresh, i.cam_z, i.imu_ok = int(k % 16 == 0), z, 1
        assert l.ah_safety_land_update(d, i, vz) & 1 == 0, "landed in a hover"
    # the levelled descent: a 0.4 m/s sink seen by the camera, then the ground stops it
    i.level_descent = 1
    for k in range(2000):
        if k % 16 == 0:
            z = max(0.33, z - 0.4 * 16 * 0.002)
        i.cam_fresh, i.cam_z = int(k % 16 == 0), z
        b = l.ah_safety_land_update(d, i, vz)
        if b & 1:
            break
    assert b & 1 and b & 4  # descent seen, landed
    # landed = still for LD_STILL_S after the sink stopped (plus the rate filter's settling)
    t_ground = (1.0 - 0.33) / 0.4
    t_landed = (k + 1) * 0.002
    assert t_ground + 0.5 <= t_landed <= t_ground + 0.5 + 0.5


def test_low_thrust_and_stillness_on_a_live_imu_land_a_normal_landing(lib):
    ffi, l, sz = lib
    d = ffi.new("uint8_t[]", sz.land)
    l.ah_safety_land_reset(d)
    vz = ffi.new("double *")
    i = land_in(ffi, thrust_frac=1.0, imu_ok=1, cam_age_s=9.0)
    for _ in range(200):
        l.ah_safety_land_update(d, i, vz)
    i.thrust_frac = 0.1  # the controller pressing into the ground
    n = 0
    while not l.ah_safety_land_update(d, i, vz) & 1:
        n += 1
        assert n < 1000
    assert (n + 1) * 0.002 == pytest.approx(0.5, abs=0.005)
    i.armed = 0
    assert l.ah_safety_land_update(d, i, vz) & 1


def test_the_descent_ramp_follows_eq_3_24_and_ends_at_zero(lib):
    ffi, l, sz = lib
    s = ffi.new("uint8_t[]", sz.descent)
    l.ah_safety_descent_reset(s)
    i = ffi.new("ah_safety_descent_in_t *")
    i.sink_speed, i.dt, i.cam_age_s = 0.4, 0.002, 9.0  # no attitude source, no camera height
    i.u_hover = [52.0, 50.0, 51.0, 50.5]
    i.cam_q = [1.0, 0.0, 0.0, 0.0]
    u = ffi.new("float[4]")
    t_acc = 0.4 / (0.05 * G0)  # sink 0.4 m/s reached at 0.05 g
    for k in range(int(2 * t_acc / 0.002)):
        src = l.ah_safety_descent_step(s, i, u)
        want = math.sqrt(0.95 if (k + 1) * 0.002 < t_acc - 1e-9 else 1.0)
        assert src == 0 and list(u) == pytest.approx([h * want for h in i.u_hover], rel=1e-6), k
    i.landed = 1
    for _ in range(int(0.5 / 0.002)):
        l.ah_safety_descent_step(s, i, u)
    assert list(u) == [0.0, 0.0, 0.0, 0.0]


def test_the_levelling_torque_turns_the_body_back_up(lib):
    ffi, l, sz = lib
    s = ffi.new("uint8_t[]", sz.descent)
    l.ah_safety_descent_reset(s)
    i = ffi.new("ah_safety_descent_in_t *")
    i.sink_speed, i.dt, i.cam_age_s, i.cam_fresh = 0.4, 0.002, 0.0, 1
    i.u_hover = [50.0] * 4
    roll = math.radians(10)  # rolled right-wing down about x_B
    i.cam_q = [math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0]
    u = ffi.new("float[4]")
    assert l.ah_safety_descent_step(s, i, u) == 2  # camera only
    # rotors 1 FR (y < 0), 2 RL (y > 0), 3 FL (y > 0), 4 RR (y < 0): tau_x = sum y_i T_i < 0 wanted
    from aerohook import params
    pos = params.default()["rotors"]["positions"]
    tau_x = sum(p[1] * (ui - 50.0) for p, ui in zip(pos, u))  # of the differential thrusts
    assert tau_x < 0 and u[1] + u[2] < u[0] + u[3]


def _qmul(a, b):
    import numpy as np
    return np.array([a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                     a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                     a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                     a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]])


def _qexp(v):
    import numpy as np
    a = float(np.linalg.norm(v))
    if a == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[math.cos(a / 2)], math.sin(a / 2) * v / a])


def _rigid_body_descent(lib, gyro_ok: bool, seconds: float = 2.0, bias=(0.02, -0.015, 0.01),
                        disturbance=(0.0, 0.0, 0.0), tilt0=(0.12, -0.08, 0.0), w0=(0.3, 0.2, 0.0)):
    """The descent closed around a rigid body of its own (not the descent's model): the base
    inertia of params.toml, rotor thrust k_t (k_r u)^2 along z_B at the rotor positions
    (eq 3.23, 3.24), Euler's equations J w' = tau - w x J w, the attitude integrated as
    q' = q (x) (0, w) / 2 in small steps. No camera; the gyro reads w + bias, and the last
    estimate below carries the true attitude and that bias; the trims balance the body (the
    rotors sit around the CoM unevenly). Returns (sources, tilts)."""
    from scipy.spatial.transform import Rotation
    import numpy as np
    from aerohook import params
    ffi, l, sz = lib
    pr = params.default()
    pos = np.array(pr["rotors"]["positions"], dtype=float)
    k_t, k_r = float(pr["rotors"]["k_t"]), float(pr["rotors"]["k_r"])
    J = np.diag([0.0162, 0.0171, 0.0330])
    s = ffi.new("uint8_t[]", sz.descent)
    l.ah_safety_descent_reset(s)
    i = ffi.new("ah_safety_descent_in_t *")
    i.sink_speed, i.dt, i.cam_age_s, i.gyro_ok = 0.4, 0.002, 9.0, int(gyro_ok)
    # the trims that balance this body: sum T = 15 N with no roll / pitch torque (least norm)
    A = np.vstack([np.ones(4), pos[:, 1], pos[:, 0]])
    thrust0 = A.T @ np.linalg.solve(A @ A.T, [15.0, 0.0, 0.0])
    i.u_hover = (np.sqrt(thrust0 / k_t) / k_r).tolist()
    rot = Rotation.from_rotvec(tilt0)
    w = np.array(w0, dtype=float)
    x, y, z, qw = rot.as_quat()
    q = np.array([qw, x, y, z])
    i.last_valid, i.last_q, i.last_w, i.last_bg = 1, [qw, x, y, z], w.tolist(), list(bias)
    u = ffi.new("float[4]")
    sources, tilts = [], []
    sub = 4
    for _ in range(int(seconds / 0.002)):
        i.gyro = (w + np.array(bias)).tolist()
        sources.append(l.ah_safety_descent_step(s, i, u))
        thrust = k_t * (k_r * np.array(list(u), dtype=float)) ** 2
        tau = np.cross(pos, np.outer(thrust, [0.0, 0.0, 1.0])).sum(axis=0)
        tau[2] = 0.0  # yaw: no part of the test
        tau = tau + np.array(disturbance)  # what the trims missed
        h = 0.002 / sub
        for _ in range(sub):
            w = w + h * (tau - np.cross(w, J @ w)) / np.diag(J)
            q = _qmul(q, _qexp(w * h))  # the exact increment of a constant rate over h
        w_, x_, y_, z_ = q / np.linalg.norm(q)
        tilts.append(math.degrees(math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (x_ * x_ + y_ * y_))))))
    return sources, tilts


def test_with_the_camera_gone_the_gyro_alone_levels_the_body(lib):
    """No camera but a live gyro: the attitude is propagated from the last estimate by the
    bias-corrected rate (source 4, gyro). An 8 deg tilt with a 0.36 rad/s rate and a 2 mN m
    torque the trim missed are levelled within 2 s (the PD law's 4 rad/s, damping 0.8, and
    its integral). Before, no source was left in this case and nothing levelled it."""
    sources, tilts = _rigid_body_descent(lib, gyro_ok=True, disturbance=(0.002, 0.0, 0.0))
    assert set(sources) == {4}
    assert max(tilts) < 9.0 and tilts[-1] < 2.0, (max(tilts), tilts[-1])


def test_with_neither_camera_nor_gyro_an_unseen_torque_tilts_as_physics_says(lib):
    """Neither camera nor gyro: the attitude dead-reckoned from the last estimate through the
    levelling torques themselves (source 3) nulls the last estimate's tilt and rate, but a
    torque the trim missed is invisible: from level and still, the body tilts as the rigid
    body does open loop, theta = tau t^2 / (2 J_xx) (0.25 rad in 2 s for 2 mN m) -- the
    physical bound of a descent with no attitude source."""
    sources, tilts = _rigid_body_descent(lib, gyro_ok=False)
    assert set(sources) == {3} and tilts[-1] < 1.5  # no disturbance: the model is the body
    sources, tilts = _rigid_body_descent(lib, gyro_ok=False, disturbance=(0.002, 0.0, 0.0),
                                         tilt0=(0.0, 0.0, 0.0), w0=(0.0, 0.0, 0.0))
    want = math.degrees(0.002 * 2.0 ** 2 / (2 * 0.0162))
    assert tilts[-1] == pytest.approx(want, rel=0.05)


def test_the_barometer_sees_the_sink_stop_when_the_camera_and_imus_are_gone(lib):
    """The land detector's height source when the camera is gone: the barometer's pressure
    altitude (here 100 Hz, 0.45 m/s down, then the ground): a descent seen, then the sink
    stopped -> touchdown, still for LD_STILL_S -> landed. No camera, no IMU."""
    ffi, l, sz = lib
    d = ffi.new("uint8_t[]", sz.land)
    l.ah_safety_land_reset(d)
    vz = ffi.new("double *")
    i = land_in(ffi, thrust_frac=1.0, cam_age_s=9.0)
    for _ in range(200):  # take-off
        l.ah_safety_land_update(d, i, vz)
    i.level_descent, i.thrust_frac = 1, 0.9
    z, t, t_ground, bits = 120.0, 0.0, None, 0  # any datum: differences only
    touchdown_t = landed_t = None
    for k in range(1500):
        t = (k + 1) * 0.002
        if t < 1.5:
            z -= 0.45 * 0.002
        elif t_ground is None:
            t_ground = t
        i.baro_fresh, i.baro_z, i.baro_age_s = int(k % 5 == 0), z, 0.002 * (k % 5)
        bits = l.ah_safety_land_update(d, i, vz)
        if bits & 4 and t < 1.5:
            assert bits & 2 == 0, "touchdown while sinking"
        if bits & 2 and touchdown_t is None:
            touchdown_t = t
        if bits & 1 and landed_t is None:
            landed_t = t
    assert touchdown_t is not None and t_ground < touchdown_t < t_ground + 0.4
    assert landed_t == pytest.approx(touchdown_t + 0.5, abs=0.05)  # LD_STILL_S
