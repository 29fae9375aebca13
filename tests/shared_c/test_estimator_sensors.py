"""Sensor models for simulation (shared_c/src/sim/ah_sensors.c, ah_rng.c) against their
specification: noise statistics, quantization, rates and the marker z-flip geometry
(checked with scipy)."""
from __future__ import annotations

import numpy as np
from scipy import stats
from scipy.spatial.transform import Rotation

from aerohook import params
from aerohook.core.ffi import ffi, lib

VEH = params.default().to_c()


def _d(n: int):
    return ffi.new(f"double[{n}]")


def _rng(seed: int):
    r = ffi.new("ah_rng_t *")
    lib.ah_rng_seed(r, seed)
    return r


def test_rng_is_seeded_and_normal() -> None:
    a, b = _rng(5), _rng(5)
    xa = np.array([lib.ah_rng_normal(a) for _ in range(20000)])
    xb = np.array([lib.ah_rng_normal(b) for _ in range(20000)])
    assert np.array_equal(xa, xb)
    assert stats.kstest(xa, "norm").pvalue > 1e-3
    u = np.array([lib.ah_rng_uniform(a) for _ in range(20000)])
    assert u.min() >= 0.0 and u.max() < 1.0 and stats.kstest(u, "uniform").pvalue > 1e-3
    c = _rng(6)
    assert lib.ah_rng_normal(c) != xa[0]


def test_imu_noise_and_bias_walk() -> None:
    m = ffi.new("ah_imu_model_t *")
    lib.ah_sens_default_imu(VEH, m)
    dt, n, tracks = 1e-3, 400, 150
    r = _rng(11)
    omega, f = ffi.new("double[3]", [0.1, -0.2, 0.3]), ffi.new("double[3]", [0.0, 0.0, 9.80665])
    g, a = _d(3), _d(3)
    first, bias_g, bias_a = [], [], []
    for _ in range(tracks):
        s = ffi.new("ah_imu_state_t *")
        for k in range(n):
            lib.ah_sens_imu(m, s, r, omega, f, dt, g, a)
            if k == 0:
                first.append([g[0] - 0.1, a[2] - 9.80665])
        bias_g.append(list(s.b_g))
        bias_a.append(list(s.b_a))
    first = np.array(first)
    # white noise: sigma = density / sqrt(dt) (eqs 3.87, 3.89)
    np.testing.assert_allclose(first.std(axis=0), [m.gyro_noise_density / np.sqrt(dt), m.accel_noise_density / np.sqrt(dt)],
                               rtol=0.15)
    # bias random walk: variance = walk^2 * t (eqs 3.88, 3.90)
    t = n * dt
    np.testing.assert_allclose(np.std(bias_g), m.gyro_bias_walk * np.sqrt(t), rtol=0.15)
    np.testing.assert_allclose(np.std(bias_a), m.accel_bias_walk * np.sqrt(t), rtol=0.15)


def test_encoder_quantization() -> None:
    m = ffi.new("ah_enc_model_t *")
    lib.ah_sens_default_enc(VEH, m)
    r = _rng(3)
    step = 2 * np.pi / 4096
    th, thd, tm, tdm = _d(2), _d(2), _d(2), _d(2)
    for x in np.linspace(-2.0, 2.0, 157):
        th[0], th[1], thd[0], thd[1] = x, -0.5 * x, 0.7 * x, -x
        lib.ah_sens_encoders(m, r, th, thd, tm, tdm)
        for i, want in enumerate((x, -0.5 * x)):
            counts = tm[i] / step
            assert abs(counts - round(counts)) < 1e-9 and abs(tm[i] - want) <= step / 2 + 1e-12
        for i, want in enumerate((0.7 * x, -x)):
            assert abs(tdm[i] - want) <= m.rate_lsb / 2 + 1e-12


def test_baro_and_mag() -> None:
    b = ffi.new("ah_baro_model_t *")
    lib.ah_sens_default_baro(b)
    r = _rng(8)
    drift = ffi.new("double *")
    alt = np.array([lib.ah_sens_baro(b, drift, r, 2.0, 0.02) for _ in range(3000)])
    assert abs(alt.mean() - (b.datum + 2.0)) < 0.05
    assert abs(alt.std() - b.sigma) < 0.03
    mm = ffi.new("ah_mag_model_t *")
    lib.ah_sens_default_mag(mm)
    rot = Rotation.from_rotvec([0.3, -0.2, 1.0])
    q = ffi.new("double[4]", list(np.roll(rot.as_quat(), 1)))
    out = _d(3)
    samples = []
    for _ in range(2000):
        lib.ah_sens_mag(mm, r, q, out)
        samples.append(list(out))
    samples = np.array(samples)
    np.testing.assert_allclose(samples.mean(axis=0), rot.inv().apply(list(mm.field_W)), atol=5e-4)
    np.testing.assert_allclose(samples.std(axis=0), mm.sigma, rtol=0.1)


def _camera(p_flip: float, p_drop: float, noise: bool):
    c = ffi.new("ah_cam_model_t *")
    lib.ah_sens_default_cam(VEH, c)
    c.p_flip, c.p_drop = p_flip, p_drop
    if not noise:
        c.pos_sigma = c.att_sigma = 0.0
    return c


def test_camera_rates_and_flip_geometry() -> None:
    r = _rng(21)
    rot = Rotation.from_rotvec([0.1, -0.05, 0.7])
    p_W = np.array([0.3, -0.2, 1.2])
    pw, qw = ffi.new("double[3]", list(p_W)), ffi.new("double[4]", list(np.roll(rot.as_quat(), 1)))
    pc, qc = _d(3), _d(4)
    c = _camera(0.1, 0.3, True)
    codes = np.array([lib.ah_sens_camera(c, r, pw, qw, pc, qc) for _ in range(5000)])
    drop = np.mean(codes == lib.AH_CAM_DROPPED)
    flip = np.sum(codes == lib.AH_CAM_FLIPPED) / np.sum(codes != lib.AH_CAM_DROPPED)
    assert abs(drop - 0.3) < 0.03 and abs(flip - 0.1) < 0.02

    # noise-free: a good frame is the body pose moved through the fixed transform
    R_BC = Rotation.from_quat(np.roll(list(VEH.camera_q_BC), -1))
    cam_p = p_W + rot.apply(list(VEH.camera_pos_B))
    cam_R = rot * R_BC
    c = _camera(0.0, 0.0, False)
    assert lib.ah_sens_camera(c, r, pw, qw, pc, qc) == lib.AH_CAM_GOOD
    np.testing.assert_allclose(list(pc), cam_p, atol=1e-12)
    assert (Rotation.from_quat(np.roll(list(qc), -1)).inv() * cam_R).magnitude() < 1e-9
    # a flipped frame: seen from the reported pose, the marker (at the origin, axes of
    # {W}) sits where it really is in the image, but its z axis points the other way
    c = _camera(1.0, 0.0, False)
    assert lib.ah_sens_camera(c, r, pw, qw, pc, qc) == lib.AH_CAM_FLIPPED
    flip_R = Rotation.from_quat(np.roll(list(qc), -1))
    marker_in_cam_true = cam_R.inv().apply(-cam_p)
    marker_in_cam_flip = flip_R.inv().apply(-np.array(list(pc)))
    np.testing.assert_allclose(marker_in_cam_flip, marker_in_cam_true, atol=1e-9)
    z_true = cam_R.inv().apply([0, 0, 1.0])
    z_flip = flip_R.inv().apply([0, 0, 1.0])
    np.testing.assert_allclose(z_flip, -z_true, atol=1e-9)
    assert np.linalg.norm(np.array(list(pc)) - cam_p) > 1.0   # the pose computed back is far off
