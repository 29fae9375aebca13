"""The estimator's time update at a fraction of the IMU rate: IMU samples accumulated
into a delta angle and delta velocity (coning and sculling terms kept as functions of
the biases) and one unscented time update over them.

References: the numpy filter of tests/helpers/est_reference.py propagating each of its
39 sigma points sample by sample with its own biases (exact rotation products), and,
for the strapdown terms themselves, the exact product of the held-rate rotations and
a fine numerical integral of the specific force through them.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook.estimator import Estimator
from helpers import est_reference as ref


def _start(rng: np.random.Generator):
    q0 = ref.wxyz(Rotation.from_rotvec(rng.normal(0, 0.5, 3)))
    x0 = np.zeros(19)
    x0[3:6] = rng.normal(0, 1, 3)
    x0[6:9] = rng.normal(0, 1, 3)
    x0[9:13] = rng.normal(0, 0.3, 4)
    x0[13:16] = rng.normal(0, 0.1, 3)
    x0[16:19] = rng.normal(0, 0.01, 3)
    A = rng.normal(0, 1, (19, 19))
    P0 = A @ A.T * 1e-3 + np.diag(np.full(19, 1e-4))
    P0[9:13, :] = P0[:, 9:13] = 0.0  # the joints are uncoupled from the body, as in flight
    P0[9:13, 9:13] = np.diag([1e-3, 1e-3, 1e-2, 1e-2])
    return q0, x0, P0


def _same_quat(a: np.ndarray, b: np.ndarray) -> float:
    return float(min(np.abs(a - b).max(), np.abs(a + b).max()))


@pytest.mark.parametrize("k", [1, 2, 4])
def test_accumulated_update_matches_sigma_points_propagated_sample_by_sample(k: int) -> None:
    """k samples, one time update: the C mean and covariance against the 39-point UT whose
    points are each propagated through the k samples with their own biases. k = 1 is
    the same model to rounding; more samples differ by the third-order terms the
    accumulator drops (|alpha|^2 |ups| with alpha ~ 5e-3 rad, ups ~ 1e-2 m/s)."""
    rng = np.random.default_rng(7 + k)
    q0, x0, P0 = _start(rng)
    est = Estimator(q0=q0, x0=x0, P0=P0)
    npy = ref.Reference(ref.Config(), q0, x0, P0)
    dt, tol, tol_q = 1e-3, 0.0, 0.0
    for rep in range(5):
        gyro = rng.normal(0, 3.0, (k, 3))
        accel = np.array([0.0, 0.0, 9.8]) + rng.normal(0, 2.0, (k, 3))
        for g, a in zip(gyro, accel):
            assert est.imu_sample(g, a, dt)
        assert est.pending_samples == k
        assert est.time_update() and est.pending_samples == 0
        npy.predict_samples(gyro, accel, np.full(k, dt))
        # what the two leave apart, summed over the updates so far: the dropped rotation of
        # the specific force, |R(exp a) - (1 + [a]x)| |ups| <= |a|^2 |ups| / 2, and the
        # third-order coning terms (BCH, <= |a|^3 / 6 with margin)
        a_n, u_n = np.linalg.norm(gyro.sum(0) * dt), np.linalg.norm(accel.sum(0) * dt)
        tol += 1e-11 if k == 1 else 0.5 * a_n ** 2 * u_n
        tol_q += 1e-12 if k == 1 else a_n ** 3 / 6.0
        assert np.abs(est.x - npy.x).max() < tol, (rep, np.abs(est.x - npy.x).max(), tol)
        assert np.abs(est.P - npy.P).max() < tol, (rep, np.abs(est.P - npy.P).max())
        assert _same_quat(est.state["q"], npy.q) < tol_q, (rep, _same_quat(est.state["q"], npy.q), tol_q)
        assert est.time == pytest.approx((rep + 1) * k * dt, rel=1e-12)


def _fine_truth(q0: np.ndarray, gyro: np.ndarray, accel: np.ndarray, dt: float, sub: int = 2000):
    """Held rates and specific forces: attitude by the exact product of the rotations,
    velocity (gravity aside) by the midpoint rule over sub steps of each sample."""
    R, dv = ref.rot(q0), np.zeros(3)
    for g, a in zip(gyro, accel):
        h = dt / sub
        for i in range(sub):
            dv += (R * Rotation.from_rotvec(g * (i + 0.5) * h)).apply(a) * h
        R = R * Rotation.from_rotvec(g * dt)
    return R, dv


def test_coning_and_sculling_terms_against_the_exact_strapdown_integral() -> None:
    """A coning motion (the rate vector turns between the two samples) with a large
    specific force: with the corrections the two-sample update is within the third-order
    residual of the exact solution; without them (q exp(sum alpha), R(q) sum ups) it
    would be off by the second-order terms, a hundred times more."""
    rng = np.random.default_rng(3)
    dt = 1e-3
    gyro = np.array([[8.0, 0.0, 1.0], [0.0, 8.0, 1.0]])   # [rad/s], the axis turns 90 deg
    accel = np.array([[3.0, -2.0, 15.0], [-1.0, 4.0, 12.0]])
    q0 = ref.wxyz(Rotation.from_rotvec(rng.normal(0, 0.4, 3)))
    P0 = np.diag(np.full(19, 1e-14))  # sigma points on top of the mean: the mean is the strapdown
    est = Estimator(q0=q0, P0=P0)
    for g, a in zip(gyro, accel):
        assert est.imu_sample(g, a, dt)
    assert est.time_update()
    R_true, dv_true = _fine_truth(q0, gyro, accel, dt)
    att_err = (ref.rot(est.state["q"]).inv() * R_true).magnitude()
    dv = est.state["v"] - np.array([0.0, 0.0, -9.80665]) * 2 * dt
    # the same without the second-order terms
    R_plain = ref.rot(q0) * Rotation.from_rotvec(gyro.sum(0) * dt)
    att_plain = (R_plain.inv() * R_true).magnitude()
    dv_plain = ref.rot(q0).apply(accel.sum(0) * dt)
    assert att_plain > 1e-5  # the coning term is there to be missed: |a1 x a2| / 2 = 3.2e-5 rad
    assert att_err < att_plain / 100.0, (att_err, att_plain)
    assert np.linalg.norm(dv_plain - dv_true) > 1e-4
    assert np.linalg.norm(dv - dv_true) < np.linalg.norm(dv_plain - dv_true) / 30.0


def _omega_hat(est: Estimator) -> np.ndarray:
    return np.array(list(est.c_state[0].omega_hat))


def test_every_sample_is_checked_and_read_at_the_imu_rate() -> None:
    """A bad sample is refused on its own (the accumulated ones stay), the bias-corrected
    rate follows every sample, and the stuck-accelerometer detector counts samples, not
    time updates."""
    est = Estimator(stuck_samples=20)
    bg = np.array([0.01, -0.02, 0.005])
    x = est.x
    x[16:19] = bg
    est2 = Estimator(q0=[1, 0, 0, 0], x0=x, stuck_samples=20)
    g = np.array([0.1, 0.2, -0.3])
    a = np.array([0.0, 0.0, 9.8])
    assert est2.imu_sample(g, a, 1e-3)
    assert np.allclose(_omega_hat(est2), g - bg, atol=1e-15)
    assert not est2.imu_sample([np.nan, 0, 0], a, 1e-3)
    assert est2.pending_samples == 1 and est2.stats["imu"]["invalid"] == 1
    assert est2.imu_sample(2 * g, a + 0.01, 1e-3)
    assert np.allclose(_omega_hat(est2), 2 * g - bg, atol=1e-15)  # fresh before any update
    assert est2.pending_samples == 2 and est2.time_update()
    assert est2.time == pytest.approx(2e-3, rel=1e-12)
    # 20 identical accelerometer samples, a time update every 2: stuck after 20 samples
    for n in range(1, 25):
        assert est2.imu_sample(g, a, 1e-3)
        if n % 2 == 0:
            assert est2.time_update()
        assert est2.accel_stuck == (n >= 21), n  # sample 1 sets the value, 20 repeats of it follow
    assert "accel_stuck" in est2.faults
    # the accumulator never spans more than the estimator takes at once
    est3 = Estimator(dt_max=0.0105)
    for _ in range(10):
        assert est3.imu_sample(g, a, 1e-3)
    assert not est3.imu_sample(g, a, 1e-3) and est3.pending_samples == 10
    assert est3.time_update() and est3.time == pytest.approx(0.01, rel=1e-12)
    assert est.time_update() and est.time == 0.0  # nothing pending: nothing done


def test_predict_divider_default_is_the_tunable() -> None:
    """EST_PRED_DIV of params.toml is the C default (ah_est_default_params) and within range."""
    from aerohook import params

    tun = {t["name"]: t for t in params.default().to_dict()["tunable"]}["EST_PRED_DIV"]
    est = Estimator()
    assert est.config["predict_div"] == tun["default"] == 2
    assert tun["type"] == "int32" and tun["min"] == 1 and tun["max"] >= 2
