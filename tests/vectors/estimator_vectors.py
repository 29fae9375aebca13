"""Estimator reference vectors for the C test (tests/shared_c/c/test_estimator.c): a
short simulated flight run through the independent numpy reference
(tests/helpers/est_reference.py, scipy rotations), and one unscented transform computed
by filterpy."""
from __future__ import annotations

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, unscented_transform
from scipy.spatial.transform import Rotation

from helpers import est_reference as ref

K = 40          # IMU steps
DT = 1e-3
SEED = 4242


def _flight() -> dict[str, np.ndarray]:
    cfg = ref.Config()
    tr = ref.truth_trajectory(K * DT, DT)
    rng = np.random.default_rng(SEED)
    sig0 = np.r_[[0.02] * 3, [0.05] * 3, [0.05] * 3, [0.005] * 2, [0.02] * 2, [0.05] * 3, [0.005] * 3]
    P0 = np.diag(sig0 ** 2)
    P0[3, 6] = P0[6, 3] = 0.5 * sig0[3] * sig0[6]   # some correlation
    x0 = np.zeros(19)
    x0[3:6], x0[6:9] = tr["p"][0] + 0.01, tr["v"][0]
    x0[9:11], x0[11:13] = tr["theta"][0], tr["theta_dot"][0]
    q0 = ref.wxyz(ref.rot(tr["q"][0]) * Rotation.from_rotvec([0.01, -0.01, 0.005]))
    est = ref.Reference(cfg, q0, x0, P0)
    gyro = tr["omega"][:K] + 0.002 + rng.normal(0, 2e-3, (K, 3))
    accel = tr["f_B"][:K] + 0.03 + rng.normal(0, 2e-2, (K, 3))
    enc = np.hstack([tr["theta"][1:K + 1] + rng.normal(0, 4e-4, (K, 2)),
                     tr["theta_dot"][1:K + 1] + rng.normal(0, 1e-2, (K, 2))])
    R = ref.rot(tr["q"][1:K + 1])
    cam_p = tr["p"][1:K + 1] + R.apply(cfg.cam_pos_B) + rng.normal(0, 0.01, (K, 3))
    cam_q = ref.wxyz(R * ref.rot(cfg.cam_q_BC) * Rotation.from_rotvec(rng.normal(0, 0.01, (K, 3))))
    mag = R.inv().apply(cfg.mag_ref) + rng.normal(0, 5e-3, (K, 3))
    # per step: 1 encoders, 2 camera, 4 magnetometer (after the predict of that step)
    what = np.zeros(K)
    what[4::5] += 1
    what[[15, 31]] += 2
    what[[9, 22, 37]] += 4
    cam_age = 0.02
    mid = K // 2
    out_mid = None
    accepted = []
    for k in range(K):
        est.predict(gyro[k], accel[k], DT)
        if int(what[k]) & 1:
            accepted.append(est.update_encoders(enc[k, :2], enc[k, 2:]))
        if int(what[k]) & 2:
            accepted.append(est.update_camera(cam_p[k], cam_q[k], cam_age))
        if int(what[k]) & 4:
            accepted.append(est.update_mag(mag[k]))
        if k + 1 == mid:
            out_mid = (est.x.copy(), est.q.copy(), est.P.copy())
    assert all(accepted)
    vehicle = np.r_[cfg.gravity, cfg.gyro_nd, cfg.accel_nd, cfg.gyro_bw, cfg.accel_bw, 4096.0,
                    cfg.cam_pos_B, cfg.cam_q_BC, -3.14159, -2.0944, 3.14159, 2.0944]
    return {
        "vehicle": vehicle, "q0": q0, "x0": x0, "p0": P0.ravel(), "dt": np.array([DT]), "age": np.array([cam_age]),
        "gyro": gyro, "accel": accel, "enc": enc, "cam_p": cam_p, "cam_q": cam_q, "mag": mag, "what": what,
        "mid_x": out_mid[0], "mid_q": out_mid[1], "mid_p": out_mid[2].ravel(),
        "end_x": est.x, "end_q": est.q, "end_p": est.P.ravel(),
    }


def _ut() -> dict[str, np.ndarray]:
    n = 4
    rng = np.random.default_rng(7)
    x = rng.normal(size=n)
    a = rng.normal(size=(n, n))
    P = a @ a.T / n + 0.1 * np.eye(n)
    pts = MerweScaledSigmaPoints(n, alpha=0.5, beta=2.0, kappa=1.0)
    sig = pts.sigma_points(x, P)
    Y = np.stack([sig[:, 0] ** 3 - sig[:, 1], np.sin(sig[:, 2]) * sig[:, 3]], axis=1)
    m, Pyy = unscented_transform(Y, pts.Wm, pts.Wc)
    return {"ut_x": x, "ut_p": P.ravel(), "ut_sigma": sig, "ut_mean": m, "ut_cov": Pyy.ravel()}


def make() -> dict[str, np.ndarray]:
    out = _flight()
    out.update(_ut())
    return out
