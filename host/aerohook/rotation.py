"""Quaternion and rotation functions of the C core (shared_c/src/flight/ah_rotation.c).

Conventions (SPEC section 3): q = [w, x, y, z], Hamilton product, q maps body to
world, omega in the body frame. Every function takes array-likes and returns new
float64 arrays; leading batch dimensions are accepted (``(..., 4)``).

The one place for quaternions and Euler angles on the Python side: Euler angles are
always (roll, pitch, yaw) in that order, the ZYX (yaw-pitch-roll) sequence
R = Rz(yaw) Ry(pitch) Rx(roll) of aerospace and of MAVLink's ATTITUDE, pitch in
[-pi/2, pi/2] (``to_euler``, ``from_euler``, ``euler_matrix``, ``yaw``).
"""
from __future__ import annotations

import numpy as np

from .core.ffi import check, dptr, ffi, lib

__all__ = [
    "mul", "conj", "normalize", "rotate", "rotate_inv", "to_matrix", "from_matrix", "xi",
    "omega_matrix", "propagate", "from_rotvec", "to_rotvec", "to_grp", "from_grp",
    "to_euler", "from_euler", "euler_matrix", "yaw", "dh_transform", "dh_chain",
]


def _batch(x, n: int, name: str) -> np.ndarray:
    a = np.ascontiguousarray(x, dtype=np.float64)
    if a.shape[-1:] != (n,):
        raise ValueError(f"{name} must have last dimension {n}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or Inf")
    return a


def _map(fn, out_shape: tuple[int, ...], *args: np.ndarray) -> np.ndarray:
    """Apply a C function row by row over the broadcast leading dimensions."""
    lead = np.broadcast_shapes(*(a.shape[:-1] for a in args))
    ins = [np.ascontiguousarray(np.broadcast_to(a, lead + a.shape[-1:]).reshape(-1, a.shape[-1])) for a in args]
    out = np.empty((int(np.prod(lead, dtype=int)),) + out_shape)
    for k in range(out.shape[0]):
        o = out[k]
        fn(*[dptr(i[k]) for i in ins], dptr(o))
    return out.reshape(lead + out_shape)


def mul(p, q) -> np.ndarray:
    """Hamilton product p (x) q (eq 3.9a)."""
    return _map(lib.ah_quat_mul, (4,), _batch(p, 4, "p"), _batch(q, 4, "q"))


def conj(q) -> np.ndarray:
    """Conjugate q* (the inverse of a unit quaternion)."""
    return _map(lib.ah_quat_conj, (4,), _batch(q, 4, "q"))


def normalize(q) -> np.ndarray:
    """q / |q|; raises for a zero quaternion."""
    a = _batch(q, 4, "q").copy()
    for row in a.reshape(-1, 4):
        check(lib.ah_quat_normalize(dptr(row)), "normalize")
    return a


def rotate(q, v) -> np.ndarray:
    """R(q) v by Rodrigues' formula (eq 3.14)."""
    return _map(lib.ah_quat_rotate, (3,), _batch(q, 4, "q"), _batch(v, 3, "v"))


def rotate_inv(q, v) -> np.ndarray:
    """R(q)^T v."""
    return _map(lib.ah_quat_rotate_inv, (3,), _batch(q, 4, "q"), _batch(v, 3, "v"))


def to_matrix(q) -> np.ndarray:
    """Rotation matrix R(q) (eq 3.12, sign corrected)."""
    return _map(lib.ah_quat_to_mat, (3, 3), _batch(q, 4, "q"))


def from_matrix(r) -> np.ndarray:
    """Quaternion (w >= 0) of a rotation matrix."""
    a = np.ascontiguousarray(r, dtype=np.float64)
    if a.shape[-2:] != (3, 3):
        raise ValueError(f"r must have shape (..., 3, 3), got {a.shape}")
    return _map(lib.ah_quat_from_mat, (4,), a.reshape(a.shape[:-2] + (9,)))


def xi(q) -> np.ndarray:
    """Xi(q), 4x3 (eq 3.15): q_dot = 0.5 Xi(q) omega."""
    return _map(lib.ah_quat_xi, (4, 3), _batch(q, 4, "q"))


def omega_matrix(omega_B, dt: float) -> np.ndarray:
    """Omega(omega) 4x4 (eq 3.16b): q_{k+1} = Omega q_k."""
    w = _batch(omega_B, 3, "omega_B")
    return _map(lambda wp, o: lib.ah_quat_omega(wp, float(dt), o), (4, 4), w)


def propagate(q, omega_B, dt: float) -> np.ndarray:
    """q (x) dq(omega_B dt): one step of constant body rate (eq 3.16)."""
    return _map(lambda qp, wp, o: lib.ah_quat_propagate(qp, wp, float(dt), o), (4,),
                _batch(q, 4, "q"), _batch(omega_B, 3, "omega_B"))


def from_rotvec(rv) -> np.ndarray:
    """Rotation vector -> quaternion (eq 5.5)."""
    return _map(lib.ah_quat_from_rotvec, (4,), _batch(rv, 3, "rv"))


def to_rotvec(q) -> np.ndarray:
    """Quaternion -> rotation vector with angle in [0, pi]."""
    return _map(lib.ah_quat_to_rotvec, (3,), _batch(q, 4, "q"))


def to_grp(dq, a: float = 1.0, f: float = 4.0) -> np.ndarray:
    """Error quaternion -> generalized Rodrigues parameters (eq 5.21)."""
    def fn(qp, o):
        check(lib.ah_grp_from_quat(qp, float(a), float(f), o), "to_grp")
    return _map(fn, (3,), _batch(dq, 4, "dq"))


def from_grp(dtheta, a: float = 1.0, f: float = 4.0) -> np.ndarray:
    """Generalized Rodrigues parameters -> error quaternion (eq 5.22)."""
    def fn(dp, o):
        check(lib.ah_quat_from_grp(dp, float(a), float(f), o), "from_grp")
    return _map(fn, (4,), _batch(dtheta, 3, "dtheta"))


def to_euler(q) -> np.ndarray:
    """(roll, pitch, yaw) [rad] (..., 3) of quaternions (..., 4): R(q) = Rz(yaw) Ry(pitch) Rx(roll).
    Quaternions are normalised first (telemetry is float32). At pitch = +-pi/2 only
    yaw - roll (yaw + roll) is defined: roll is then 0 and yaw carries the rest, so the
    angles still describe the same rotation."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    s = np.clip(2.0 * (w * y - x * z), -1.0, 1.0)  # sin(pitch) = -R[2, 0]
    pitch = np.arcsin(s)
    lock = np.abs(s) > 1.0 - 1e-12
    roll = np.where(lock, 0.0, np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)))
    yaw_ = np.where(lock, np.arctan2(2.0 * (w * z - x * y), 1.0 - 2.0 * (x * x + z * z)),  # -R[0, 1], R[1, 1]
                    np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))
    return np.stack([roll, pitch, yaw_], axis=-1)


def from_euler(rpy) -> np.ndarray:
    """Quaternions [w, x, y, z] (..., 4) of (roll, pitch, yaw) [rad] (..., 3):
    q = q_z(yaw) q_y(pitch) q_x(roll)."""
    a = np.asarray(rpy, dtype=np.float64)
    if a.shape[-1:] != (3,):
        raise ValueError(f"rpy must have shape (..., 3), got {a.shape}")
    cr, cp, cy = np.moveaxis(np.cos(0.5 * a), -1, 0)
    sr, sp, sy = np.moveaxis(np.sin(0.5 * a), -1, 0)
    return np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], axis=-1)


def euler_matrix(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (..., 3, 3) of (roll, pitch, yaw) [rad]."""
    return to_matrix(from_euler(rpy))


def yaw(q) -> np.ndarray:
    """Heading [rad] of quaternions (..., 4): the yaw of ``to_euler`` (the direction of
    x_B projected on the ground, from +x of the world)."""
    q = np.asarray(q, dtype=np.float64)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.arctan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def _dh_rows(rows) -> "ffi.CData":
    rows = list(rows)
    c = ffi.new("ah_dh_row_t[]", len(rows))
    for i, r in enumerate(rows):
        c[i].alpha, c[i].a, c[i].d = float(r["alpha"]), float(r["a"]), float(r["d"])
        c[i].theta_offset = float(r.get("theta_offset", 0.0))
    return c


def dh_transform(row: dict, theta: float) -> np.ndarray:
    """^{i-1}T_i (eq 3.31) of one modified-DH row {alpha, a, d, theta_offset}."""
    out = np.empty((4, 4))
    lib.ah_dh_transform(_dh_rows([row]), float(theta), dptr(out))
    return out


def dh_chain(rows, theta) -> np.ndarray:
    """^0T_i for every row (eq 3.32), shape (n, 4, 4)."""
    rows = list(rows)
    th = np.zeros(len(rows))
    t_in = np.asarray(theta, dtype=np.float64).ravel()
    th[: t_in.size] = t_in
    out = np.empty((len(rows), 4, 4))
    check(lib.ah_dh_chain(_dh_rows(rows), dptr(th), len(rows), dptr(out)), "dh_chain")
    return out
