"""IMU and magnetometer samples from a MAVLink telemetry log (.tlog).

HIGHRES_IMU carries SI values (m/s^2, rad/s, gauss); RAW_IMU and SCALED_IMU carry
integers in milli-g, milli-rad/s and milli-gauss (the ArduPilot / PX4 scaling).
MAVLink gives them in the body FRD frame: they are turned into FLU here (y and z
negated), so at rest and level the accelerometer reads +g on z. Magnetic fields
come out in tesla (1 gauss = 1e-4 T).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import InputError
from .csv_input import G0

__all__ = ["ImuLog", "read_imu"]

_TYPES = ["HIGHRES_IMU", "RAW_IMU", "SCALED_IMU"]
_FRD_TO_FLU = np.array([1.0, -1.0, -1.0])


@dataclass
class ImuLog:
    t: np.ndarray        # [s]
    gyro: np.ndarray     # (n, 3) FLU [rad/s]
    accel: np.ndarray    # (n, 3) FLU [m/s^2]
    mag: np.ndarray      # (n, 3) FLU [T]
    message: str         # the message type used
    skipped_nan: int


def read_imu(path: str | Path) -> ImuLog:
    """The first IMU message type found in the log (HIGHRES_IMU preferred)."""
    from ..mavlink.tlog import read_messages

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    rows: dict[str, list[list[float]]] = {k: [] for k in _TYPES}
    try:
        for m in read_messages(p, _TYPES):
            k = m.get_type()
            if k == "HIGHRES_IMU":
                rows[k].append([m.time_usec * 1e-6, m.xgyro, m.ygyro, m.zgyro, m.xacc, m.yacc, m.zacc,
                                m.xmag * 1e-4, m.ymag * 1e-4, m.zmag * 1e-4])
            else:
                t = m.time_usec * 1e-6 if k == "RAW_IMU" else m.time_boot_ms * 1e-3
                rows[k].append([t, m.xgyro * 1e-3, m.ygyro * 1e-3, m.zgyro * 1e-3,
                                m.xacc * 1e-3 * G0, m.yacc * 1e-3 * G0, m.zacc * 1e-3 * G0,
                                m.xmag * 1e-7, m.ymag * 1e-7, m.zmag * 1e-7])
    except Exception as exc:  # pymavlink raises many kinds on a corrupt file
        raise InputError(f"{p}: not a readable tlog ({exc.__class__.__name__}: {exc})") from None
    for k in _TYPES:
        if rows[k]:
            a = np.asarray(rows[k], dtype=float)
            ok = np.all(np.isfinite(a), axis=1)
            a = a[ok]
            if a.shape[0] < 2:
                break
            a = a[np.argsort(a[:, 0], kind="stable")]
            return ImuLog(a[:, 0] - a[0, 0], a[:, 1:4] * _FRD_TO_FLU, a[:, 4:7] * _FRD_TO_FLU,
                          a[:, 7:10] * _FRD_TO_FLU, k, int((~ok).sum()))
    raise InputError(f"{p}: no usable {', '.join(_TYPES)} messages in the log")
