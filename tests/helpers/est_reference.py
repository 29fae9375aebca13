"""Independent numpy reference of the UAM estimator (thesis section 5.2) and the
kinematic truth trajectories its tests fly.

Written from the thesis equations, not from the C: quaternion algebra comes from
scipy's Rotation, the unscented transform works on whole sigma-point arrays, the
generalized Rodrigues parameters are coded from eqs 5.21-5.22, and every
measurement (the linear ones too) goes through the full unscented update, so the
C's linear shortcut for encoders and barometer is checked, not copied.

Error state order (as in ah_est.h): dtheta 0:3, p 3:6, v 6:9, theta 9:11,
theta_dot 11:13, b_a 13:16, b_g 16:19.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

N = 19
# square-root order of the estimator (ah_est.c): attitude, b_g, b_a, v, p, theta, theta_dot
SQRT_ORDER = np.r_[0:3, 16:19, 13:16, 6:9, 3:6, 9:11, 11:13]
ATT, POS, VEL, TH, THD, BA, BG = (slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 11), slice(11, 13),
                                  slice(13, 16), slice(16, 19))


# ---------------------------------------------------------------- quaternions
def rot(q_wxyz: np.ndarray) -> Rotation:
    q = np.asarray(q_wxyz, dtype=float)
    return Rotation.from_quat(np.roll(q, -1, axis=-1))


def wxyz(r: Rotation) -> np.ndarray:
    return np.roll(r.as_quat(), 1, axis=-1)


def grp_from_quat(dq: np.ndarray, a: float, f: float) -> np.ndarray:
    """eq 5.21 on (..., 4) quaternions, sign chosen with w >= 0."""
    dq = np.where(dq[..., :1] < 0.0, -dq, dq)
    return f / (a + dq[..., :1]) * dq[..., 1:]


def quat_from_grp(dth: np.ndarray, a: float, f: float) -> np.ndarray:
    """eqs 5.22a-b on (..., 3) vectors."""
    n2 = np.sum(dth * dth, axis=-1, keepdims=True)
    w = (-a * n2 + f * np.sqrt(f * f + (1.0 - a * a) * n2)) / (f * f + n2)
    return np.concatenate([w, (a + w) / f * dth], axis=-1)


# ---------------------------------------------------------------- unscented transform
@dataclass
class UT:
    n: int
    alpha: float = 1.0
    beta: float = 2.0
    kappa: float = 0.0

    def __post_init__(self) -> None:
        lam = self.alpha ** 2 * (self.n + self.kappa) - self.n        # eq 5.9
        self.c = self.n + lam
        self.wm = np.full(2 * self.n + 1, 0.5 / self.c)                 # eq 5.10c (n + lambda)
        self.wc = self.wm.copy()
        self.wm[0] = lam / self.c                                       # eq 5.10a
        self.wc[0] = lam / self.c + 1.0 - self.alpha ** 2 + self.beta   # eq 5.10b

    def sigma(self, x: np.ndarray, P: np.ndarray, order: np.ndarray | None = None) -> np.ndarray:
        """eq 5.8; the square root is the Cholesky factor of P with the states taken
        in ``order`` (any square root is valid; the estimator fixes this one)."""
        if order is None:
            S = np.linalg.cholesky(P)
        else:
            S = np.zeros_like(P)
            S[order, :] = np.linalg.cholesky(P[np.ix_(order, order)])
        S = S * np.sqrt(self.c)
        return np.vstack([x, x + S.T, x - S.T])

    def mean(self, Y: np.ndarray) -> np.ndarray:
        return self.wm @ Y                                              # eq 5.12a

    def cov(self, Y: np.ndarray, y: np.ndarray, X: np.ndarray | None = None, x: np.ndarray | None = None):
        D = Y - y
        if X is None:
            return (D * self.wc[:, None]).T @ D                         # eq 5.12b
        return ((X - x) * self.wc[:, None]).T @ D                       # eq 5.16


# ---------------------------------------------------------------- the filter
@dataclass
class Config:
    gravity: float = 9.80665
    a: float = 1.0
    f: float = 4.0
    gyro_nd: float = 6.632e-5
    accel_nd: float = 6.865e-4
    gyro_bw: float = 1.0e-5
    accel_bw: float = 1.0e-4
    joint_rate_walk: float = 20.0
    cam_pos_B: np.ndarray = field(default_factory=lambda: np.array([0.05, 0.0, -0.04]))
    cam_q_BC: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0, 0.0]))
    cam_pos_sigma: float = 0.01
    cam_att_sigma: float = 0.01
    latency_comp: bool = True
    enc_theta_sigma: float = 0.5 * 2 * np.pi / 4096
    enc_rate_sigma: float = 0.007
    baro_sigma: float = 0.1
    baro_ref_sigma: float = 0.01
    baro_ref_samples: int = 100
    mag_sigma: float = 0.05
    mag_ref: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.2, -0.43]))
    gating: bool = True
    gate_camera: float = 22.458
    gate_encoders: float = 18.467
    gate_baro: float = 10.828
    gate_mag: float = 10.828
    accel_bias_max: float = 0.6
    gyro_bias_max: float = 0.1


class Reference:
    """The estimator of section 5.2 in numpy (one state, no fault handling beyond the gates)."""

    def __init__(self, cfg: Config, q0: np.ndarray, x0: np.ndarray, P0: np.ndarray):
        self.c = cfg
        self.ut = UT(N)
        self.q = np.asarray(q0, float) / np.linalg.norm(q0)
        self.x = np.array(x0, float)
        self.x[ATT] = 0.0
        self.P = np.array(P0, float)
        self.omega_hat = np.zeros(3)
        self.baro_ref: float | None = None
        self._baro_acc: list[float] = []

    # sigma points of the error state and their attitudes (eqs 5.8, 5.22, 5.25)
    def _sigma(self):
        X = self.ut.sigma(self.x, self.P, SQRT_ORDER)
        R = rot(self.q) * rot(quat_from_grp(X[:, ATT], self.c.a, self.c.f))
        return X, R

    def _finish(self, xnew: np.ndarray, Pnew: np.ndarray) -> None:
        """USQUE reset (eq 5.30), bias clamp, symmetric P."""
        q = wxyz(rot(self.q) * rot(quat_from_grp(xnew[ATT], self.c.a, self.c.f)))
        self.q = q / np.linalg.norm(q)
        self.x = xnew.copy()
        self.x[ATT] = 0.0
        self.x[BA] = np.clip(self.x[BA], -self.c.accel_bias_max, self.c.accel_bias_max)
        self.x[BG] = np.clip(self.x[BG], -self.c.gyro_bias_max, self.c.gyro_bias_max)
        self.P = 0.5 * (Pnew + Pnew.T)

    def predict(self, gyro: np.ndarray, accel: np.ndarray, dt: float) -> None:
        self.predict_samples(np.atleast_2d(gyro), np.atleast_2d(accel), np.atleast_1d(dt))

    def predict_samples(self, gyro: np.ndarray, accel: np.ndarray, dts: np.ndarray) -> None:
        """One time update over IMU samples (rows), each sigma point propagated sample by
        sample with its own biases: the attitude by the exact product of the held-rate
        rotations (eq 5.26), the velocity by each sample's specific force rotated with
        the attitude at the sample's start plus the rotation within it, R (1 + [a/2]x) u
        (the held-sample sculling term), eq 5.34d."""
        c = self.c
        X, R = self._sigma()
        Rn, dv = R, np.zeros((X.shape[0], 3))
        for g, f, dt in zip(gyro, accel, dts):
            alpha = (g - X[:, BG]) * dt                                 # eq 5.32
            ups = (f - X[:, BA]) * dt
            dv += Rn.apply(ups + 0.5 * np.cross(alpha, ups))
            Rn = Rn * Rotation.from_rotvec(alpha)                       # eq 5.26
        T = float(np.sum(dts))
        Y = X.copy()
        Y[:, POS] = X[:, POS] + X[:, VEL] * T                           # eq 5.34a
        Y[:, VEL] = X[:, VEL] + dv + np.array([0.0, 0.0, -c.gravity]) * T  # eq 5.34d, SPEC gravity
        Y[:, TH] = X[:, TH] + X[:, THD] * T                             # eq 5.34c
        dq = wxyz(Rn[0].inv() * Rn)                                     # eq 5.27
        Y[:, ATT] = grp_from_quat(dq, c.a, c.f)                         # eq 5.21
        y = self.ut.mean(Y)
        Pn = self.ut.cov(Y, y)
        q = np.zeros(N)                                                  # eq 5.14, eqs 3.87-3.90
        q[ATT] = c.gyro_nd ** 2 * T
        q[VEL] = c.accel_nd ** 2 * T
        q[BA] = c.accel_bw ** 2 * T
        q[BG] = c.gyro_bw ** 2 * T
        q[THD] = c.joint_rate_walk ** 2 * T
        self.q = wxyz(Rn[0])
        self._finish(y, Pn + np.diag(q))
        self.omega_hat = gyro[-1] - self.x[BG]

    def _update(self, X: np.ndarray, Z: np.ndarray, z: np.ndarray, r: np.ndarray, gate: float) -> bool:
        zm = self.ut.mean(Z)
        S = self.ut.cov(Z, zm) + np.diag(r)                             # eq 5.15 + R
        Pxz = self.ut.cov(Z, zm, X, self.x)                             # eq 5.16
        nu = z - zm
        nis = float(nu @ np.linalg.solve(S, nu))
        if self.c.gating and nis > gate:
            return False
        K = np.linalg.solve(S, Pxz.T).T                                 # eq 5.17
        self._finish(self.x + K @ nu, self.P - K @ S @ K.T)              # eqs 5.18
        return True

    def update_camera(self, p_WC: np.ndarray, q_WC: np.ndarray, age: float = 0.0) -> bool:
        c = self.c
        qbm = rot(q_WC) * rot(c.cam_q_BC).inv()
        if c.latency_comp and age > 0.0:
            qbm = qbm * Rotation.from_rotvec(self.omega_hat * age)
        dth_m = grp_from_quat(wxyz(rot(self.q).inv() * qbm), c.a, c.f)  # eqs 5.28-5.29
        X, R = self._sigma()
        Z = np.empty((X.shape[0], 6))
        Z[:, :3] = X[:, POS] + R.apply(c.cam_pos_B) - (X[:, VEL] * age if c.latency_comp else 0.0)
        Z[:, 3:] = X[:, ATT]                                            # eq 5.37
        r = np.r_[np.full(3, c.cam_pos_sigma ** 2), np.full(3, c.cam_att_sigma ** 2)]
        return self._update(X, Z, np.r_[p_WC, dth_m], r, c.gate_camera)

    def update_encoders(self, theta: np.ndarray, theta_dot: np.ndarray) -> bool:
        X, _ = self._sigma()
        Z = np.hstack([X[:, TH], X[:, THD]])                            # eq 3.91
        r = np.r_[np.full(2, self.c.enc_theta_sigma ** 2), np.full(2, self.c.enc_rate_sigma ** 2)]
        return self._update(X, Z, np.r_[theta, theta_dot], r, self.c.gate_encoders)

    def update_baro(self, alt: float) -> bool:
        """Datum: mean of alt - p_z over the first samples taken while the height is known."""
        if self.baro_ref is None:
            if self.P[5, 5] <= self.c.baro_ref_sigma ** 2:
                self._baro_acc.append(alt - self.x[5])
                if len(self._baro_acc) >= self.c.baro_ref_samples:
                    self.baro_ref = float(np.mean(self._baro_acc))
            return False
        X, _ = self._sigma()
        return self._update(X, X[:, 5:6], np.array([alt - self.baro_ref]), np.array([self.c.baro_sigma ** 2]),
                            self.c.gate_baro)

    def update_mag(self, m_B: np.ndarray) -> bool:
        X, R = self._sigma()
        m_W = R.apply(m_B)
        ref = np.arctan2(self.c.mag_ref[1], self.c.mag_ref[0])
        h = np.angle(np.exp(1j * (np.arctan2(m_W[:, 1], m_W[:, 0]) - ref)))
        h = h[0] + np.angle(np.exp(1j * (h - h[0])))                   # unwrapped about point 0
        return self._update(X, h[:, None], np.zeros(1), np.array([self.c.mag_sigma ** 2]), self.c.gate_mag)


# ---------------------------------------------------------------- kinematic truth
def truth_trajectory(duration: float, dt: float, gravity: float = 9.80665, scale: float = 1.0,
                     imu: str = "instant") -> dict[str, np.ndarray]:
    """A smooth analytic flight: position, ZYX Euler attitude and joint angles are
    sums of sinusoids; velocity, body rates and specific force are their exact
    derivatives. Returns arrays over t = 0, dt, ..., and 'rows' (n x 20) in the
    layout of ah_est_sim.h: p, q, v, theta, theta_dot, omega_B, f_B.

    imu="instant": the rows' omega_B and f_B are the exact values at t_k.
    imu="increment": they are the exact mean rate and specific force over
    [t_k, t_k+1] as a delta-angle / delta-velocity IMU reports them,
    rotvec(q_k^-1 q_k+1) / dt and R_k^T ((v_k+1 - v_k) / dt - g_W): what the
    filter's one-step integration (eqs 3.16, 5.34d) consumes. Sampling the
    instantaneous rate instead leaves a discretization error of 0.5 dt d(omega)/dt,
    ~1e-4 rad/s on this trajectory, which the filter (rightly confident about a
    gyro bias walking at 1e-5 rad/s^2/sqrt(Hz)) reads as a wandering bias; the
    consistency test uses "increment" so that it measures the filter, not the
    sampling of the truth."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    s = scale
    # position: figure-eight-ish at 1 m height
    wx, wy, wz = 0.5, 0.7, 0.9
    p = np.stack([0.8 * s * np.sin(wx * t), 0.6 * s * np.sin(wy * t + 0.3), 1.0 + 0.2 * s * np.sin(wz * t)], axis=1)
    v = np.stack([0.8 * s * wx * np.cos(wx * t), 0.6 * s * wy * np.cos(wy * t + 0.3), 0.2 * s * wz * np.cos(wz * t)], axis=1)
    acc = np.stack([-0.8 * s * wx ** 2 * np.sin(wx * t), -0.6 * s * wy ** 2 * np.sin(wy * t + 0.3),
                    -0.2 * s * wz ** 2 * np.sin(wz * t)], axis=1)
    # attitude: roll, pitch, yaw (ZYX), a few degrees of tilt, slow yaw swing
    ar, ap, ay = 0.15 * s, 0.12 * s, 0.8 * s
    fr, fp, fy = 1.3, 1.1, 0.3
    roll, droll = ar * np.sin(fr * t), ar * fr * np.cos(fr * t)
    pitch, dpitch = ap * np.sin(fp * t + 0.5), ap * fp * np.cos(fp * t + 0.5)
    yaw, dyaw = 0.3 + ay * np.sin(fy * t), ay * fy * np.cos(fy * t)
    R = Rotation.from_euler("ZYX", np.stack([yaw, pitch, roll], axis=1))
    q = wxyz(R)
    q = np.where(q[:, :1] < 0, -q, q)
    sr, cr, sp, cp = np.sin(roll), np.cos(roll), np.sin(pitch), np.cos(pitch)
    omega = np.stack([droll - dyaw * sp, dpitch * cr + dyaw * cp * sr, -dpitch * sr + dyaw * cp * cr], axis=1)
    f_B = R.inv().apply(acc + np.array([0.0, 0.0, gravity]))          # SPEC: R^T (a_W - g_W)
    # joints: yaw joint swings, pitch joint swings about a bent pose
    th = np.stack([0.4 * s * np.sin(0.8 * t), 0.3 + 0.25 * s * np.sin(1.2 * t)], axis=1)
    thd = np.stack([0.4 * s * 0.8 * np.cos(0.8 * t), 0.25 * s * 1.2 * np.cos(1.2 * t)], axis=1)
    if imu == "increment":
        omega = omega.copy()
        f_B = f_B.copy()
        omega[:-1] = (R[:-1].inv() * R[1:]).as_rotvec() / dt
        f_B[:-1] = R[:-1].inv().apply(np.diff(v, axis=0) / dt + np.array([0.0, 0.0, gravity]))
    elif imu != "instant":
        raise ValueError("imu must be 'instant' or 'increment'")
    rows = np.hstack([p, q, v, th, thd, omega, f_B])
    return {"t": t, "p": p, "q": q, "v": v, "a": acc, "omega": omega, "f_B": f_B, "theta": th,
            "theta_dot": thd, "rows": np.ascontiguousarray(rows)}
