"""ENU/FLU <-> NED/FRD at the MAVLink boundary (SPEC section 3).

Inside aerohook everything is ENU (world) and FLU (body). MAVLink's NED/FRD
messages are converted here and nowhere else on the host side:
x_ned = y_enu, y_ned = x_enu, z_ned = -z_enu; FRD = FLU with y and z negated.
Quaternions and Euler angles themselves live in ``aerohook.rotation``.
"""
from __future__ import annotations

import numpy as np

from . import rotation

__all__ = ["ned_to_enu", "enu_to_ned", "flu_to_frd", "frd_to_flu", "quat_ned_frd_to_enu_flu",
           "quat_enu_flu_to_ned_frd"]

# both maps are their own inverse
_W = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # NED <-> ENU
_B = np.diag([1.0, -1.0, -1.0])                                        # FRD <-> FLU


def ned_to_enu(v) -> np.ndarray:
    """World vector(s) (..., 3) from NED to ENU."""
    return np.asarray(v, dtype=float) @ _W.T


enu_to_ned = ned_to_enu


def flu_to_frd(v) -> np.ndarray:
    """Body vector(s) (..., 3) from FLU to FRD (HIL_SENSOR, HIGHRES_IMU)."""
    return np.asarray(v, dtype=float) @ _B.T


frd_to_flu = flu_to_frd


def quat_ned_frd_to_enu_flu(q) -> np.ndarray:
    """Attitude quaternion [w, x, y, z] mapping FRD->NED into the one mapping FLU->ENU."""
    r = rotation.to_matrix(np.asarray(q, dtype=float))
    return rotation.from_matrix(_W @ r @ _B)


quat_enu_flu_to_ned_frd = quat_ned_frd_to_enu_flu
