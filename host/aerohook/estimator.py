"""The UAM state estimator (thesis section 5.2, shared_c/src/flight/ah_est*.c) from Python.

``Estimator`` is a thin wrapper over one C ``ah_est_t`` and its ``ah_est_params_t``:

>>> est = Estimator()                       # default vehicle parameters
>>> est.predict(gyro_B, accel_B, 0.001)     # IMU-driven time update
>>> est.update_camera(p_W, q_WB)            # True when applied, False when rejected

Measurements return True when applied and False when rejected, either by their
chi-square gate or as invalid input (NaN/Inf, out of range); the reason is counted
in ``stats`` and the estimate is left exactly as it was. Arrays of the wrong shape
raise ``ValueError``. Keyword ``config`` sets fields of ``ah_est_params_t`` by name
(``gating=False``, ``cam_pos_sigma=0.02``, ``joint_rate_walk=...``; see ah_est.h).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from .core.ffi import ffi, lib

__all__ = ["Estimator", "SENSORS", "FAULTS", "N"]

N = lib.AH_EST_N
SENSORS = {"imu": lib.AH_EST_IMU, "camera": lib.AH_EST_CAMERA, "encoders": lib.AH_EST_ENCODERS,
           "baro": lib.AH_EST_BARO, "mag": lib.AH_EST_MAG}
FAULTS = {"imu_input": lib.AH_EST_FAULT_IMU_INPUT, "accel_stuck": lib.AH_EST_FAULT_ACCEL_STUCK,
          "gated": lib.AH_EST_FAULT_GATED, "meas_input": lib.AH_EST_FAULT_MEAS_INPUT,
          "cov_repaired": lib.AH_EST_FAULT_COV_REPAIRED, "numeric": lib.AH_EST_FAULT_NUMERIC,
          "camera_relock": lib.AH_EST_FAULT_CAM_RELOCK, "camera_timeout": lib.AH_EST_FAULT_CAM_TIMEOUT}
# error-state layout (eq 5.35 in the order of ah_est.h)
SLICES = {"att": slice(0, 3), "p": slice(3, 6), "v": slice(6, 9), "theta": slice(9, 11),
          "theta_dot": slice(11, 13), "b_a": slice(13, 16), "b_g": slice(16, 19)}


def _vec(x, n: int, name: str) -> np.ndarray:
    a = np.array(x, dtype=np.float64, order="C", copy=True).reshape(-1) if np.ndim(x) else None
    if a is None or a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {np.shape(x)}")
    return a


def _cbuf(a: np.ndarray):
    return ffi.cast("double *", ffi.from_buffer(a))


_PREDICT, _BODY_POSE, _CAMERA = (int(ffi.cast("uintptr_t", ffi.addressof(lib, name)))
                                 for name in ("ah_est_predict", "ah_est_update_body_pose", "ah_est_update_camera"))

try:  # float64 arrays straight into the C core; None in a build without the extension
    from ._fastcall import est2 as _est2, est_rows as _est_rows
except ImportError:  # pragma: no cover
    _est2 = _est_rows = None


class Estimator:
    """19-error-state unscented quaternion estimator (one C ``ah_est_t``)."""

    def __init__(self, params: Any = None, *, q0=None, x0=None, P0=None, **config: Any):
        from . import params as params_mod

        prm = params if params is not None else params_mod.default()
        self._vehicle = prm.to_c()
        self._p = ffi.new("ah_est_params_t *")
        lib.ah_est_default_params(self._vehicle, self._p)
        for key, value in config.items():
            self._set_param(key, value)
        self._e = ffi.new("ah_est_t *")
        self._e_addr, self._p_addr = (int(ffi.cast("uintptr_t", c)) for c in (self._e, self._p))
        self._baro_deferred = 0
        q = _vec([1.0, 0.0, 0.0, 0.0] if q0 is None else q0, 4, "q0")
        x = None if x0 is None else _vec(x0, N, "x0")
        Pm = None
        if P0 is not None:
            Pm = np.array(P0, dtype=np.float64, order="C", copy=True)
            if Pm.shape == (N,):
                Pm = np.diag(Pm)
            if Pm.shape != (N, N):
                raise ValueError(f"P0 must have shape ({N},) or ({N}, {N}), got {Pm.shape}")
        st = lib.ah_est_init(self._e, self._p, _cbuf(q), ffi.NULL if x is None else _cbuf(x),
                             ffi.NULL if Pm is None else _cbuf(Pm))
        if st != lib.AH_OK:
            raise ValueError(f"cannot initialise the estimator (status {st}): check q0, x0, P0 and the UT/GRP config")

    # ---- configuration ------------------------------------------------------------
    def _set_param(self, key: str, value: Any) -> None:
        if key not in dir(self._p):
            raise ValueError(f"unknown estimator setting '{key}' (see ah_est_params_t in ah_est.h)")
        cur = getattr(self._p, key)
        if isinstance(cur, (int, float)):
            v = float(value) if isinstance(cur, float) else int(bool(value) if isinstance(value, bool) else value)
            if isinstance(v, float) and not np.isfinite(v):
                raise ValueError(f"{key} must be finite")
            setattr(self._p, key, v)
        else:
            arr = np.asarray(value, dtype=np.float64).ravel()
            if arr.size != len(cur) or not np.all(np.isfinite(arr)):
                raise ValueError(f"{key} must be {len(cur)} finite numbers")
            for i, v in enumerate(arr):
                cur[i] = float(v)

    @property
    def config(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key in dir(self._p):
            v = getattr(self._p, key)
            out[key] = v if isinstance(v, (int, float)) else list(v)
        return out

    @property
    def c_state(self):
        """The underlying ``ah_est_t *`` (cffi) and ``ah_est_params_t *``."""
        return self._e, self._p

    # ---- filter steps -------------------------------------------------------------
    def predict(self, gyro_B, accel_B, dt: float) -> bool:
        if _est2 is not None:  # float64 arrays straight into the C core (aerohook._fastcall)
            try:
                return _est2(_PREDICT, self._e_addr, self._p_addr, gyro_B, 3, accel_B, 3, dt) == lib.AH_OK
            except (TypeError, ValueError):
                pass          # lists, other dtypes or shapes: the checked path converts or says what is wrong
        g = _vec(gyro_B, 3, "gyro_B")
        a = _vec(accel_B, 3, "accel_B")
        st = lib.ah_est_predict(self._e, self._p, _cbuf(g), _cbuf(a), float(dt))
        return st == lib.AH_OK

    def imu_sample(self, gyro_B, accel_B, dt: float) -> bool:
        """One IMU sample into the accumulator (checked, counted, the bias-corrected rate
        updated) without a time update: ``time_update`` then propagates over all the
        samples taken since the last one, as the flight application does every
        ``predict_div`` samples (EST_PRED_DIV)."""
        g = _vec(gyro_B, 3, "gyro_B")
        a = _vec(accel_B, 3, "accel_B")
        return lib.ah_est_imu_add(self._e, self._p, _cbuf(g), _cbuf(a), float(dt)) == lib.AH_OK

    def time_update(self) -> bool:
        """The unscented time update over the accumulated IMU samples (True, and nothing
        done, when none are pending)."""
        return lib.ah_est_time_update(self._e, self._p) == lib.AH_OK

    @property
    def pending_samples(self) -> int:
        """IMU samples accumulated since the last time update."""
        return int(self._e.acc.n)

    def predict_rows(self, gyro_B, accel_B, dt: float) -> np.ndarray:
        """``predict`` over N IMU samples in one call (a log replay between two
        measurements): gyro_B, accel_B (N, 3) float64 arrays; returns the (N,) bools
        ``predict`` would have returned one by one (a refused row changes nothing and
        the next rows still run)."""
        g, a = np.asarray(gyro_B), np.asarray(accel_B)
        for name, x in (("gyro_B", g), ("accel_B", a)):
            if x.dtype != np.float64:
                raise TypeError(f"{name} must be a float64 array, got {x.dtype}")
            if x.ndim != 2 or x.shape[1] != 3 or x.shape[0] != g.shape[0]:
                raise ValueError(f"{name} must have shape (N, 3) with the same N, got {x.shape}")
            if not x.flags.c_contiguous:
                raise ValueError(f"{name} must be C-contiguous (use np.ascontiguousarray({name}))")
        dt = float(dt)
        if _est_rows is not None:
            return _est_rows(_PREDICT, self._e_addr, self._p_addr, g, a, dt)
        return np.array([self.predict(g[k], a[k], dt) for k in range(g.shape[0])], dtype=bool)  # pragma: no cover

    def update_camera(self, p_W, q_WB, *, age: float = 0.0, frame: str = "body") -> bool:
        """Camera pose measurement. ``frame='body'``: p_W, q_WB is the body pose;
        ``frame='camera'``: the camera's own pose in {W} (p_WC, q_WC)."""
        if _est2 is not None and frame in ("body", "camera"):
            try:
                return _est2(_BODY_POSE if frame == "body" else _CAMERA, self._e_addr, self._p_addr, p_W, 3, q_WB, 4,
                            age) == lib.AH_OK
            except (TypeError, ValueError):
                pass
        p = _vec(p_W, 3, "p_W")
        q = _vec(q_WB, 4, "q_WB")
        if frame == "body":
            st = lib.ah_est_update_body_pose(self._e, self._p, _cbuf(p), _cbuf(q), float(age))
        elif frame == "camera":
            st = lib.ah_est_update_camera(self._e, self._p, _cbuf(p), _cbuf(q), float(age))
        else:
            raise ValueError("frame must be 'body' or 'camera'")
        return st == lib.AH_OK

    def update_encoders(self, theta, theta_dot) -> bool:
        th = _vec(theta, 2, "theta")
        thd = _vec(theta_dot, 2, "theta_dot")
        return lib.ah_est_update_encoders(self._e, self._p, _cbuf(th), _cbuf(thd)) == lib.AH_OK

    def update_baro(self, alt: float) -> bool:
        """Barometric altitude [m, any datum]. Until the datum is known (the mean of
        ``baro_ref_samples`` samples taken once the height is known to
        ``baro_ref_sigma``, again after ``baro_reset``) samples return False and are
        counted in ``stats['baro']['deferred']``."""
        st = lib.ah_est_update_baro(self._e, self._p, float(alt))
        if st == lib.AH_EST_DEFERRED:
            self._baro_deferred += 1
        return st == lib.AH_OK

    def baro_reset(self) -> None:
        lib.ah_est_baro_reset(self._e)

    def update_mag(self, m_B) -> bool:
        m = _vec(m_B, 3, "m_B")
        return lib.ah_est_update_mag(self._e, self._p, _cbuf(m)) == lib.AH_OK

    # ---- results ------------------------------------------------------------------
    @property
    def state(self) -> dict[str, np.ndarray]:
        x = np.frombuffer(ffi.buffer(self._e.x), dtype=np.float64).copy()
        q = np.frombuffer(ffi.buffer(self._e.q), dtype=np.float64).copy()
        return {"p": x[SLICES["p"]], "q": q, "theta": x[SLICES["theta"]], "v": x[SLICES["v"]],
                "theta_dot": x[SLICES["theta_dot"]], "b_a": x[SLICES["b_a"]], "b_g": x[SLICES["b_g"]]}

    @property
    def x(self) -> np.ndarray:
        """The 19-vector in error-state order (attitude part zero)."""
        return np.frombuffer(ffi.buffer(self._e.x), dtype=np.float64).copy()

    @property
    def P(self) -> np.ndarray:
        return np.frombuffer(ffi.buffer(self._e.P), dtype=np.float64).copy().reshape(N, N)

    @property
    def time(self) -> float:
        return float(self._e.time)

    @property
    def stats(self) -> dict[str, dict[str, float]]:
        out = {}
        for name, i in SENSORS.items():
            s = self._e.stats[i]
            out[name] = {"accepted": int(s.accepted), "gated": int(s.gated), "invalid": int(s.invalid),
                         "rejected": int(s.gated) + int(s.invalid), "last_nis": float(s.last_nis)}
        out["baro"]["deferred"] = self._baro_deferred
        out["cov_repairs"] = int(self._e.cov_repairs)  # type: ignore[assignment]
        return out

    @property
    def faults(self) -> set[str]:
        bits = int(self._e.faults)
        return {name for name, b in FAULTS.items() if bits & b}

    def clear_faults(self) -> None:
        self._e.faults = 0

    @property
    def since_camera(self) -> float:
        """Seconds since the last accepted camera frame (since init if none)."""
        return float(self._e.time - self._e.camera_time)

    @property
    def accel_stuck(self) -> bool:
        return bool(self._e.accel_stuck)

    def nees(self, q_true, x_true) -> float:
        """e^T P^-1 e of a true state (q, 19-vector with the attitude part ignored)."""
        q = _vec(q_true, 4, "q_true")
        x = _vec(x_true, N, "x_true")
        out = ffi.new("double *")
        st = lib.ah_est_nees(self._e, self._p, _cbuf(q), _cbuf(x), ffi.NULL, out)
        if st != lib.AH_OK:
            raise ValueError(f"NEES failed (status {st})")
        return float(out[0])


# ---- the scaled unscented transform of ah_ut.h on its own -------------------------------
def ut_weights(n: int, alpha: float = 1.0, beta: float = 2.0, kappa: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(Wm, Wc), each 2n+1 long, eqs 5.9-5.10 (5.10c corrected to 1/(2(n+lambda)))."""
    w = ffi.new("ah_ut_weights_t *")
    if lib.ah_ut_weights(int(n), float(alpha), float(beta), float(kappa), w) != lib.AH_OK:
        raise ValueError("bad unscented-transform parameters (need 1 <= n <= 24, alpha > 0, n + lambda > 0)")
    wm = np.full(2 * n + 1, w.wi)
    wc = wm.copy()
    wm[0], wc[0] = w.wm0, w.wc0
    return wm, wc


def ut_sigma_points(x, P, alpha: float = 1.0, beta: float = 2.0, kappa: float = 0.0) -> np.ndarray:
    """(2n+1, n) sigma points of eq 5.8 from mean x and covariance P."""
    xa = np.ascontiguousarray(x, dtype=np.float64).ravel()
    n = xa.size
    Pa = np.ascontiguousarray(P, dtype=np.float64)
    if Pa.shape != (n, n):
        raise ValueError(f"P must be ({n}, {n})")
    w = ffi.new("ah_ut_weights_t *")
    if lib.ah_ut_weights(n, float(alpha), float(beta), float(kappa), w) != lib.AH_OK:
        raise ValueError("bad unscented-transform parameters")
    L = np.zeros((n, n))
    chi = np.zeros((2 * n + 1, n))
    if lib.ah_ut_sigma_points(w, _cbuf(xa), _cbuf(Pa), _cbuf(L), _cbuf(chi)) != lib.AH_OK:
        raise ValueError("P is not positive definite")
    return chi


def ut_transform(fn, x, P, alpha: float = 1.0, beta: float = 2.0, kappa: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Mean and covariance of fn(x) for x ~ N(x, P) by the scaled UT in C (eqs 5.7-5.12)."""
    chi = ut_sigma_points(x, P, alpha, beta, kappa)
    n = chi.shape[1]
    Y = np.ascontiguousarray(np.array([np.atleast_1d(fn(c)) for c in chi], dtype=np.float64))
    m = Y.shape[1]
    w = ffi.new("ah_ut_weights_t *")
    lib.ah_ut_weights(n, float(alpha), float(beta), float(kappa), w)
    ym = np.zeros(m)
    Pyy = np.zeros((m, m))
    if lib.ah_ut_mean_cov(w, m, _cbuf(Y), _cbuf(ym), _cbuf(Pyy)) != lib.AH_OK:
        raise ValueError("output dimension must be 1..24")
    return ym, Pyy
