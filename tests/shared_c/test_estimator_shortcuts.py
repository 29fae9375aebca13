"""The estimator's exact shortcuts, each checked where it could be wrong:

- the time update factors only the 9 columns of the square root its sigma points move
  (attitude, b_g, b_a) and checks all of P positive definite on a schedule (every 8th
  update, or at once when a diagonal entry is not positive);
- the camera update evaluates the 31 sigma points of the body's 15 factor columns (the
  joints come last in the square root, so the last 4 columns move the joints alone).

Reference: the numpy filter of tests/helpers/est_reference.py, which factors all of P
and evaluates every one of the 39 sigma points, here from a covariance in which the
joints are correlated with the body (in flight they are uncoupled, and the skyline
factor skips them: this is the case the shortcuts must get right without that help).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from aerohook.estimator import Estimator
from helpers import est_reference as ref

DT = 1e-3


def _same_quat(a: np.ndarray, b: np.ndarray) -> float:
    return float(min(np.abs(a - b).max(), np.abs(a + b).max()))


def _coupled_start(rng: np.random.Generator):
    q0 = ref.wxyz(Rotation.from_rotvec(rng.normal(0, 0.3, 3)))
    # x0 [att, p, v, theta, theta_dot, b_a, b_g]: spreads per block, the attitude part zero
    x0 = rng.normal(size=19) * np.repeat([0.0, 0.5, 0.3, 0.2, 0.02, 0.002], [3, 3, 3, 4, 3, 3])
    sig = np.r_[[0.02] * 3, [0.05] * 3, [0.05] * 3, [0.005] * 2, [0.02] * 2, [0.05] * 3, [0.005] * 3]
    C = np.full((19, 19), 0.3) + 0.7 * np.eye(19)        # every pair correlated, joints included
    C += 0.05 * (lambda a: a + a.T)(rng.normal(size=(19, 19)))
    P0 = np.diag(sig) @ C @ np.diag(sig)
    assert np.linalg.eigvalsh(P0).min() > 0
    return q0, x0, P0


def test_shortcuts_match_the_39_point_filter_with_the_joints_coupled() -> None:
    """120 IMU steps with camera, magnetometer, encoder and barometer updates, C against
    numpy, to 1e-9 (the tolerance of the 500-step reference test); the joint-body
    cross-covariance stays well away from zero until the encoders start."""
    rng = np.random.default_rng(31)
    q0, x0, P0 = _coupled_start(rng)
    cfg = ref.Config(baro_ref_sigma=1.0, baro_ref_samples=1)
    est = Estimator(q0=q0, x0=x0, P0=P0, baro_ref_sigma=1.0, baro_ref_samples=1)
    npy = ref.Reference(cfg, q0, x0, P0)
    R_BC = ref.rot(cfg.cam_q_BC)
    worst, updates = 0.0, {"cam": 0, "mag": 0, "enc": 0, "baro": 0}
    for k in range(120):
        g = rng.normal(0, 0.5, 3)
        a = np.array([0.0, 0.0, 9.8]) + rng.normal(0, 1.0, 3)
        assert est.predict(g, a, DT)   # one sample per time update: the reference's model exactly
        npy.predict(g, a, DT)
        R = ref.rot(est.state["q"]) * Rotation.from_rotvec(rng.normal(0, 0.01, 3))
        if k % 10 == 1:
            p_c = est.state["p"] + R.apply(cfg.cam_pos_B) + rng.normal(0, 0.01, 3)
            q_c = ref.wxyz(R * R_BC)
            ra, rb = est.update_camera(p_c, q_c, frame="camera", age=0.0), npy.update_camera(p_c, q_c, 0.0)
            assert ra == rb
            updates["cam"] += ra
        if k % 10 == 5:
            m = R.inv().apply(cfg.mag_ref)
            ra, rb = est.update_mag(m), npy.update_mag(m)
            assert ra == rb
            updates["mag"] += ra
        if k == 99:
            coupled = float(np.abs(est.P[9:13, :9]).max())
        if k % 10 == 7 and k > 100:   # the encoders pin the joints down and decouple them: late
            th, thd = est.state["theta"] + rng.normal(0, 1e-3, 2), est.state["theta_dot"] + rng.normal(0, 1e-2, 2)
            ra, rb = est.update_encoders(th, thd), npy.update_encoders(th, thd)
            assert ra == rb
            updates["enc"] += ra
        if k % 10 == 9:
            alt = est.state["p"][2] + rng.normal(0, 0.05)
            ra, rb = est.update_baro(alt), npy.update_baro(alt)
            assert ra == rb
            updates["baro"] += ra
        worst = max(worst, float(np.abs(est.x - npy.x).max()), float(np.abs(est.P - npy.P).max()),
                    _same_quat(est.state["q"], npy.q))
    assert worst < 1e-9, worst
    assert min(updates["cam"], updates["mag"], updates["enc"]) > 0, updates
    assert coupled > 1e-5, coupled   # the joints really were coupled to the body until then


def _corrupt_trailing(est: Estimator, diagonal: bool) -> None:
    """Make P indefinite in the velocity block only (factor rows 9..11, past the 9 the
    time update factors on most calls)."""
    e, _ = est.c_state
    if diagonal:
        e.P[6 * 19 + 6] = -1e-4
    else:
        v = e.P[7 * 19 + 7]
        e.P[6 * 19 + 7] = e.P[7 * 19 + 6] = 3.0 * v   # |corr| = 3: indefinite, diagonal untouched


def test_a_covariance_indefinite_past_the_factored_columns_is_repaired_on_schedule() -> None:
    est = Estimator()
    for _ in range(3):   # past the first update, which always factors all of P
        assert est.predict([0.0, 0.0, 0.0], [0.0, 0.0, 9.8], DT)
    _corrupt_trailing(est, diagonal=False)
    assert np.linalg.eigvalsh(est.P).min() < 0
    n = 0
    while est.stats["cov_repairs"] == 0:
        assert est.predict([0.0, 0.0, 0.0], [0.0, 0.0, 9.8], DT)
        n += 1
        assert n <= 8, "the whole factor must run at least every 8th time update"
    assert "cov_repaired" in est.faults and np.linalg.eigvalsh(est.P).min() > 0


def test_a_bad_diagonal_anywhere_is_repaired_at_the_next_time_update() -> None:
    est = Estimator()
    for _ in range(3):
        assert est.predict([0.0, 0.0, 0.0], [0.0, 0.0, 9.8], DT)
    _corrupt_trailing(est, diagonal=True)
    assert est.predict([0.0, 0.0, 0.0], [0.0, 0.0, 9.8], DT)
    assert est.stats["cov_repairs"] == 1 and np.linalg.eigvalsh(est.P).min() > 0


def test_the_camera_update_checks_all_of_the_covariance() -> None:
    """The camera's 31 points need the body's columns only, but the frame still factors
    all of P: an indefinite joint block is repaired there."""
    est = Estimator()
    e, _ = est.c_state
    v = e.P[11 * 19 + 11]
    e.P[11 * 19 + 12] = e.P[12 * 19 + 11] = 3.0 * v
    est.update_camera([0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
    assert est.stats["cov_repairs"] == 1 and np.linalg.eigvalsh(est.P).min() > 0
