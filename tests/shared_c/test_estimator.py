"""The UAM estimator in C (shared_c/src/flight/ah_est*.c) through aerohook.estimator:
agreement with the independent numpy reference (tests/helpers/est_reference.py), the
Python API, and its robustness to bad input."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from helpers import est_reference as ref
from aerohook.estimator import Estimator

DT = 1e-3
SIG0 = np.r_[[0.02] * 3, [0.05] * 3, [0.05] * 3, [0.005] * 2, [0.02] * 2, [0.05] * 3, [0.005] * 3]


def _start(tr: dict, rng: np.random.Generator):
    x_true = np.zeros(19)
    x_true[3:6], x_true[6:9] = tr["p"][0], tr["v"][0]
    x_true[9:11], x_true[11:13] = tr["theta"][0], tr["theta_dot"][0]
    d = rng.normal(size=19) * SIG0
    q0 = ref.wxyz(ref.rot(tr["q"][0]) * ref.rot(ref.quat_from_grp(-d[:3], 1.0, 4.0)))
    return q0, x_true + d, np.diag(SIG0 ** 2)


def _same_quat(a: np.ndarray, b: np.ndarray) -> float:
    return float(min(np.abs(a - b).max(), np.abs(a + b).max()))


def test_c_filter_matches_numpy_reference_over_500_steps() -> None:
    """500 IMU steps of a simulated flight with every measurement type, C vs numpy, to 1e-9."""
    tr = ref.truth_trajectory(0.6, DT)
    rng = np.random.default_rng(20261213)
    q0, x0, P0 = _start(tr, rng)
    cfg = ref.Config(baro_ref_sigma=0.05, baro_ref_samples=5)
    est = Estimator(q0=q0, x0=x0, P0=P0, baro_ref_sigma=0.05, baro_ref_samples=5)
    npy = ref.Reference(cfg, q0, x0, P0)
    bias_a, bias_g = rng.normal(0, 0.05, 3), rng.normal(0, 0.005, 3)
    R_BC = ref.rot(cfg.cam_q_BC)
    worst, applied = 0.0, {"cam": 0, "enc": 0, "baro": 0, "mag": 0}
    for k in range(500):
        gyro = tr["omega"][k] + bias_g + rng.normal(0, 2e-3, 3)
        accel = tr["f_B"][k] + bias_a + rng.normal(0, 2e-2, 3)
        assert est.predict(gyro, accel, DT)
        npy.predict(gyro, accel, DT)
        j = k + 1
        R = ref.rot(tr["q"][j])
        if j % 5 == 0:
            th = tr["theta"][j] + rng.normal(0, 4e-4, 2)
            thd = tr["theta_dot"][j] + rng.normal(0, 1e-2, 2)
            a, b = est.update_encoders(th, thd), npy.update_encoders(th, thd)
            assert a == b
            applied["enc"] += a
        if j % 10 == 0:
            alt = 100.0 + tr["p"][j, 2] + rng.normal(0, 0.1)
            a, b = est.update_baro(alt), npy.update_baro(alt)
            assert a == b
            applied["baro"] += a
        if j % 10 == 5:
            m = R.inv().apply(cfg.mag_ref) + rng.normal(0, 5e-3, 3)
            a, b = est.update_mag(m), npy.update_mag(m)
            assert a == b
            applied["mag"] += a
        if j % 50 == 0:
            age = 0.03
            p_c = tr["p"][j] + R.apply(cfg.cam_pos_B) + rng.normal(0, 0.01, 3)
            q_c = ref.wxyz(R * R_BC * Rotation.from_rotvec(rng.normal(0, 0.01, 3)))
            a, b = est.update_camera(p_c, q_c, frame="camera", age=age), npy.update_camera(p_c, q_c, age)
            assert a == b
            applied["cam"] += a
        s = est.state
        worst = max(worst, float(np.abs(est.x - npy.x).max()), float(np.abs(est.P - npy.P).max()),
                    _same_quat(s["q"], npy.q))
    assert worst < 1e-9, worst
    assert min(applied.values()) > 0, applied  # every model took part
    # and the filter did its job: it is near the truth
    err = Rotation.from_quat(np.roll(est.state["q"], -1)).inv() * ref.rot(tr["q"][500])
    assert np.degrees(err.magnitude()) < 2.0
    assert np.linalg.norm(est.state["p"] - tr["p"][500]) < 0.05


def test_truth_trajectory_derivatives_are_exact() -> None:
    """Body rates and specific force of the kinematic truth against finite differences."""
    tr = ref.truth_trajectory(3.0, 1e-4)
    R = ref.rot(tr["q"])
    k = np.arange(100, len(tr["t"]) - 100, 977)
    # omega_B: q_k^-1 q_{k+1} = exp(omega dt) to O(dt^2) -> central difference
    w_fd = (R[k - 1].inv() * R[k + 1]).as_rotvec() / 2e-4
    np.testing.assert_allclose(w_fd, tr["omega"][k], atol=1e-6)
    v_fd = (tr["p"][k + 1] - tr["p"][k - 1]) / 2e-4
    np.testing.assert_allclose(v_fd, tr["v"][k], atol=1e-6)
    a_fd = (tr["v"][k + 1] - tr["v"][k - 1]) / 2e-4
    f_fd = R[k].inv().apply(a_fd + np.array([0, 0, 9.80665]))
    np.testing.assert_allclose(f_fd, tr["f_B"][k], atol=1e-6)
    th_fd = (tr["theta"][k + 1] - tr["theta"][k - 1]) / 2e-4
    np.testing.assert_allclose(th_fd, tr["theta_dot"][k], atol=1e-6)
    # the increment IMU integrates exactly through one filter step (eqs 3.16, 5.34d)
    inc = ref.truth_trajectory(3.0, 1e-3, imu="increment")
    Ri = ref.rot(inc["q"])
    j = np.arange(0, 2999, 131)
    step = Ri[j] * Rotation.from_rotvec(inc["rows"][j, 14:17] * 1e-3)
    np.testing.assert_allclose((step.inv() * Ri[j + 1]).magnitude(), 0.0, atol=1e-12)
    v_next = inc["v"][j] + (Ri[j].apply(inc["rows"][j, 17:20]) - np.array([0, 0, 9.80665])) * 1e-3
    np.testing.assert_allclose(v_next, inc["v"][j + 1], atol=1e-12)


def test_api_shapes_and_stats() -> None:
    est = Estimator()
    s = est.state
    assert set(s) == {"p", "q", "theta", "v", "theta_dot", "b_a", "b_g"}
    assert [s[k].shape for k in ("p", "q", "theta", "v", "theta_dot", "b_a", "b_g")] == \
        [(3,), (4,), (2,), (3,), (2,), (3,), (3,)]
    assert est.P.shape == (19, 19) and est.P.dtype == np.float64
    assert est.predict([0.01, 0.0, 0.0], [0.0, 0.0, 9.81], 0.001)
    assert est.update_encoders([0.0, 0.01], [0.0, 0.0])
    st = est.stats
    assert st["imu"]["accepted"] == 1 and st["encoders"]["accepted"] == 1
    assert set(st) >= {"imu", "camera", "encoders", "baro", "mag"}
    with pytest.raises(ValueError):
        est.predict([0.0, 0.0], [0.0, 0.0, 9.81], 0.001)
    with pytest.raises(ValueError):
        est.update_camera([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    with pytest.raises(ValueError):
        Estimator(no_such_setting=1.0)
    with pytest.raises(ValueError):
        Estimator(P0=-np.eye(19))


def _snapshot(est: Estimator):
    return est.x, est.state["q"], est.P


def _assert_untouched(est: Estimator, snap) -> None:
    x, q, P = snap
    assert np.array_equal(est.x, x) and np.array_equal(est.state["q"], q) and np.array_equal(est.P, P)


@pytest.mark.parametrize("call", [
    lambda e: e.predict([np.nan, 0, 0], [0, 0, 9.8], 1e-3),
    lambda e: e.predict([100.0, 0, 0], [0, 0, 9.8], 1e-3),      # beyond the 2000 dps range
    lambda e: e.predict([0, 0, 0], [0, 0, 9.8], -1e-3),
    lambda e: e.predict([0, 0, 0], [0, 0, 9.8], np.nan),
    lambda e: e.update_camera([np.nan, 0, 1], [1, 0, 0, 0]),
    lambda e: e.update_camera([0, 0, 1], [2, 0, 0, 0]),           # not a unit quaternion
    lambda e: e.update_camera([0, 0, 1e6], [1, 0, 0, 0]),
    lambda e: e.update_camera([0, 0, 1], [1, 0, 0, 0], age=5.0),  # far too old
    lambda e: e.update_encoders([0, np.nan], [0, 0]),
    lambda e: e.update_encoders([0, 10.0], [0, 0]),               # outside the joint range
    lambda e: e.update_encoders([0, 0], [0, 1e3]),
    lambda e: e.update_baro(np.inf),
    lambda e: e.update_baro(1e7),
    lambda e: e.update_mag([0, 0, 0]),
    lambda e: e.update_mag([np.nan, 1, 0]),
])
def test_bad_input_rejected_state_untouched(call) -> None:
    est = Estimator()
    for _ in range(3):
        est.predict([0.01, -0.02, 0.0], [0.1, 0.0, 9.8], 1e-3)
    est.clear_faults()
    before = est.stats
    snap = _snapshot(est)
    assert call(est) is False
    _assert_untouched(est, snap)
    after = est.stats
    assert sum(after[s]["invalid"] for s in ("imu", "camera", "encoders", "baro", "mag")) == \
        sum(before[s]["invalid"] for s in ("imu", "camera", "encoders", "baro", "mag")) + 1
    assert est.faults & {"imu_input", "meas_input"}


def test_gate_rejects_outlier_and_counts_it() -> None:
    est = Estimator(P0=np.diag(SIG0 ** 2))
    assert est.update_camera([0, 0, 0], [1, 0, 0, 0])
    snap = _snapshot(est)
    assert not est.update_camera([2.0, 0, 0], [1, 0, 0, 0])   # 2 m off
    _assert_untouched(est, snap)
    assert est.stats["camera"]["gated"] == 1 and est.stats["camera"]["last_nis"] > 1e3
    assert "gated" in est.faults
    # the thesis's filter (no gate) swallows it
    est2 = Estimator(P0=np.diag(SIG0 ** 2), gating=False)
    assert est2.update_camera([0, 0, 0], [1, 0, 0, 0])
    assert est2.update_camera([2.0, 0, 0], [1, 0, 0, 0])
    assert est2.state["p"][0] > 0.1


def test_covariance_failure_is_recovered_and_reported() -> None:
    est = Estimator()
    e, _ = est.c_state
    e.P[0] = -1.0   # destroy positive definiteness
    e.P[1] = 5.0
    assert est.predict([0.0, 0.0, 0.0], [0.0, 0.0, 9.8], 1e-3)
    assert est.stats["cov_repairs"] == 1 and "cov_repaired" in est.faults
    P = est.P
    assert np.all(np.isfinite(P)) and np.allclose(P, P.T) and np.linalg.eigvalsh(P).min() > 0
    e.P[20] = np.nan
    assert est.predict([0.0, 0.0, 0.0], [0.0, 0.0, 9.8], 1e-3)
    assert np.all(np.isfinite(est.P)) and np.all(np.isfinite(est.x))


def test_bias_clamped_and_attitude_normalized() -> None:
    x0 = np.zeros(19)
    x0[13:16] = [5.0, -5.0, 0.0]       # absurd accelerometer bias
    x0[16:19] = [1.0, 0.0, -1.0]       # absurd gyro bias
    est = Estimator(x0=x0)
    rng = np.random.default_rng(3)
    for _ in range(2000):
        est.predict(rng.normal(0, 0.5, 3), rng.normal([0, 0, 9.8], 0.5), 1e-3)
    s, cfg = est.state, est.config
    assert np.all(np.abs(s["b_a"]) <= cfg["accel_bias_max"]) and np.all(np.abs(s["b_g"]) <= cfg["gyro_bias_max"])
    assert abs(np.linalg.norm(s["q"]) - 1.0) < 1e-14


def test_body_pose_and_camera_pose_are_the_same_measurement() -> None:
    a, b = Estimator(gating=False), Estimator(gating=False)
    R_WB = Rotation.from_rotvec([0.02, -0.01, 0.3])
    q_WB = ref.wxyz(R_WB)
    p_W = np.array([0.1, -0.05, 1.0])
    cfg = a.config
    p_C = p_W + R_WB.apply(cfg["camera_pos_B"])
    q_C = ref.wxyz(R_WB * ref.rot(np.array(cfg["camera_q_BC"])))
    assert a.update_camera(p_W, q_WB) and b.update_camera(p_C, q_C, frame="camera")
    np.testing.assert_allclose(a.x, b.x, atol=1e-12)
    np.testing.assert_allclose(a.P, b.P, atol=1e-12)


@pytest.mark.parametrize("accel", [[0, np.inf, 9.8], [np.nan, 0, 9.8], [0, 0, 500.0]])
def test_unusable_accelerometer_gives_gyro_only_propagation(accel) -> None:
    """An accelerometer sample that is non-finite or beyond its 16 g range does not cost
    the gyro's: the attitude turns by the measured rate (eq 3.16: 0.5 rad/s about z for
    0.1 s is 0.05 rad), the velocity is held (no specific force to integrate, only its
    covariance grows), and each such sample is counted as invalid IMU input."""
    est = Estimator()
    for _ in range(3):
        est.predict([0.0, 0.0, 0.0], [0.1, 0.0, 9.80665], 1e-3)
    v0 = est.x[6:9].copy()
    pvv0 = est.P[6, 6]
    before = est.stats["imu"]["invalid"]
    for _ in range(100):
        assert est.predict([0.0, 0.0, 0.5], accel, 1e-3) is True
    q = est.state["q"]
    assert 2.0 * np.arctan2(q[3], q[0]) == pytest.approx(0.05, abs=1e-6)
    assert np.allclose(est.x[6:9], v0, atol=1e-12)
    assert est.P[6, 6] > pvv0
    assert est.stats["imu"]["invalid"] == before + 100
    assert {"imu_input", "accel_stuck"} <= est.faults


def test_gyro_only_propagation_matches_the_analytic_solution_and_its_covariance_grows() -> None:
    """With the accelerometer lost (NaN: the estimator's gyro-only mode) and nothing else
    fused, the filter is the analytic propagation of a rigid body on its gyro: a constant
    rate w turns the attitude by q0 (x) exp(w T / 2) (eq 3.16 in closed form), the velocity
    is held and the position moves on it (p0 + v0 T); the covariance grows as the noise
    densities say: velocity P_vv0 + (s_a^2 + s_walk^2) T, position + P_vv0 T^2 + q_v T^3/3,
    attitude (its trace) + 3 s_g^2 T + tr(P_bg0) T^2 (the unknown gyro bias integrates)."""
    sig0 = SIG0.copy()
    v0 = np.array([0.3, -0.2, 0.1])
    x0 = np.zeros(19)
    x0[6:9] = v0
    est = Estimator(q0=np.array([1.0, 0.0, 0.0, 0.0]), x0=x0, P0=np.diag(sig0 ** 2))
    p = est._p
    w = np.array([0.2, -0.1, 0.3])
    n, T = 500, 500 * DT
    for _ in range(n):
        assert est.predict(w.tolist(), [np.nan, np.nan, np.nan], DT) is True
    q = est.state["q"]
    x, y, z, qw = Rotation.from_rotvec(w * T).as_quat()
    assert _same_quat(q, np.array([qw, x, y, z])) < 1e-6  # the discrete propagation: O(dt^2) per step
    np.testing.assert_allclose(est.x[6:9], v0, atol=1e-12)
    np.testing.assert_allclose(est.x[3:6], v0 * T, atol=1e-12)
    qv = p.accel_noise_density ** 2 + p.stuck_accel_walk ** 2
    P = est.P
    np.testing.assert_allclose(np.diag(P)[6:9], sig0[6:9] ** 2 + qv * T, rtol=1e-9)
    want_pp = sig0[3:6] ** 2 + sig0[6:9] ** 2 * T ** 2 + qv * T ** 3 / 3
    np.testing.assert_allclose(np.diag(P)[3:6], want_pp, rtol=0.01)
    want_att = 3 * sig0[0] ** 2 + 3 * p.gyro_noise_density ** 2 * T + np.sum(sig0[16:19] ** 2) * T ** 2
    assert np.trace(P[0:3, 0:3]) == pytest.approx(want_att, rel=0.02)
    assert np.trace(P[0:3, 0:3]) - 3 * sig0[0] ** 2 == pytest.approx(want_att - 3 * sig0[0] ** 2, rel=0.05)  # the growth itself
