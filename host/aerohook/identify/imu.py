"""IMU biases and noise from data at rest on a level surface (thesis 4.4).

eq 4.6  bias  = (1/n) sum y_m              (the sample mean of each channel)
eq 4.7  var   = (1/n) sum (y - mu)^2       (the sample variance)
The accelerometer's mean also holds gravity: at rest and level it reads +g on z
(FLU, specific force), so its bias is mean - [0, 0, g]. The tilt of the measured
gravity from +z is reported: a surface off level by a angle a moves g sin(a) into
the horizontal bias estimates, which the rest data cannot tell apart. On a surface
known not to be level, ``level="measured"`` removes g along the measured direction
instead (only the bias along gravity is then observable).
Noise densities follow from the standard deviations at the sample rate fs:
density = std / sqrt(fs) (the white noise an Allan plot shows at tau = 1 s).

Data that is not at rest is refused: the record is cut into windows and the mean of
each is compared with the whole record's; a rotation, a push or a vibration moves
some window mean far beyond what the noise allows (MOTION_* thresholds).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import InputError
from .csv_input import G0, Column, read_csv

__all__ = ["COLUMNS", "ImuResult", "rest_calibration", "allan", "load_rest", "describe"]

COLUMNS = (Column("t", (("t_s", 1.0, "s"),)),) + tuple(
    Column(n, ((n, 1.0, u),)) for n, u in (("gx", "rad/s"), ("gy", "rad/s"), ("gz", "rad/s"),
                                            ("ax", "m/s^2"), ("ay", "m/s^2"), ("az", "m/s^2")))
MIN_SAMPLES = 50
WINDOWS = 20
# a window mean further than max(K sigma / sqrt(m), floor) from the record's mean is motion
MOTION_SIGMA = 8.0
MOTION_GYRO_FLOOR = 0.01     # rad/s (0.6 deg/s)
MOTION_ACCEL_FLOOR = 0.08    # m/s^2
GRAVITY_TOL = 0.5            # m/s^2: |mean accel| must be g within this
TILT_WARN_DEG = 2.0


@dataclass
class ImuResult:
    gyro_bias: np.ndarray
    accel_bias: np.ndarray
    gyro_noise_std: np.ndarray
    accel_noise_std: np.ndarray
    rate_hz: float
    samples: int
    duration_s: float
    tilt_deg: float
    gravity: float
    level: str = "z"
    gravity_dir: np.ndarray | None = None
    skipped_nan: int = 0
    allan: dict[str, Any] | None = None
    warnings: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        sq = np.sqrt(self.rate_hz)
        d = {"gyro_bias": self.gyro_bias.tolist(), "accel_bias": self.accel_bias.tolist(),
             "gyro_noise_std": self.gyro_noise_std.tolist(), "accel_noise_std": self.accel_noise_std.tolist(),
             "gyro_noise_density": (self.gyro_noise_std / sq).tolist(),
             "accel_noise_density": (self.accel_noise_std / sq).tolist(),
             "rate_hz": self.rate_hz, "samples": self.samples, "duration_s": self.duration_s,
             "tilt_deg": self.tilt_deg, "gravity": self.gravity, "level": self.level,
             "gravity_direction": None if self.gravity_dir is None else self.gravity_dir.tolist(),
             "skipped_nan": self.skipped_nan,
             "units": {"gyro_bias": "rad/s", "accel_bias": "m/s^2", "gyro_noise_std": "rad/s",
                       "accel_noise_std": "m/s^2", "gyro_noise_density": "rad/s/sqrt(Hz)",
                       "accel_noise_density": "m/s^2/sqrt(Hz)"},
             "warnings": self.warnings}
        if self.allan is not None:
            d["allan"] = self.allan
        return d


def _check_rest(x: np.ndarray, floor: float, what: str, unit: str) -> None:
    n = x.shape[0]
    m = n // WINDOWS
    if m < 5:
        return
    w = x[: m * WINDOWS].reshape(WINDOWS, m, 3).mean(axis=1)
    sigma = x.std(axis=0)
    limit = np.maximum(MOTION_SIGMA * sigma / np.sqrt(m), floor)
    dev = np.abs(w - x.mean(axis=0))
    k, ax = np.unravel_index(int(np.argmax(dev / limit)), dev.shape)
    if dev[k, ax] > limit[ax]:
        raise InputError(f"not at rest: motion detected on the {what} ({'xyz'[ax]} axis, window {k + 1} of {WINDOWS}: "
                         f"mean off by {dev[k, ax]:.3g} {unit}, allowed {limit[ax]:.2g}); record again with the "
                         "vehicle still on a level surface")


def rest_calibration(t, gyro, accel, gravity: float = G0, skipped_nan: int = 0, level: str = "z") -> ImuResult:
    """eq 4.6-4.7 over rest data. ``level``: "z" — the sensor sat level, gravity is removed
    on +z and every accelerometer axis gets its bias; "measured" — the surface was not
    level: gravity is removed along the measured mean direction, which leaves only the
    bias along gravity (the horizontal ones cannot be told from the tilt)."""
    if level not in ("z", "measured"):
        raise InputError(f"level must be 'z' or 'measured', got {level!r}")
    t = np.asarray(t, dtype=float)
    g = np.asarray(gyro, dtype=float)
    a = np.asarray(accel, dtype=float)
    n = t.size
    if n < MIN_SAMPLES:
        raise InputError(f"too few samples: {n}; rest calibration needs at least {MIN_SAMPLES}")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise InputError("t_s must increase strictly (sorted, no repeated stamps)")
    rate = 1.0 / float(np.median(dt))
    a_mean = a.mean(axis=0)
    norm = float(np.linalg.norm(a_mean))
    if abs(norm - gravity) > GRAVITY_TOL:
        raise InputError(f"the accelerometer's mean reads {norm:.3g} m/s^2, not gravity ({gravity:.5g}): "
                         "wrong units (m/s^2 expected), or not at rest")
    _check_rest(g, MOTION_GYRO_FLOOR, "gyroscope", "rad/s")
    _check_rest(a, MOTION_ACCEL_FLOOR, "accelerometer", "m/s^2")
    tilt = float(np.degrees(np.arccos(np.clip(a_mean[2] / norm, -1.0, 1.0))))
    warnings = []
    if level == "z":
        accel_bias = a_mean - np.array([0.0, 0.0, gravity])          # eq 4.6, gravity on +z removed
    else:
        accel_bias = a_mean * (1.0 - gravity / norm)                 # eq 4.6, gravity along the measured level
    if level == "z" and tilt > TILT_WARN_DEG:
        warnings.append(f"gravity is {tilt:.1f} deg off the sensor's +z axis: not level (or z not up), "
                        "the horizontal accelerometer biases hold g sin(tilt)")
    return ImuResult(
        gyro_bias=g.mean(axis=0),                                   # eq 4.6
        accel_bias=accel_bias,
        gyro_noise_std=g.std(axis=0),                               # eq 4.7 (1/n)
        accel_noise_std=a.std(axis=0),
        rate_hz=rate, samples=n, duration_s=float(t[-1] - t[0]), tilt_deg=tilt, gravity=gravity,
        level=level, gravity_dir=a_mean / norm, skipped_nan=skipped_nan, warnings=warnings)


def _slope_point(taus: np.ndarray, dev: np.ndarray, slope: float) -> int | None:
    """Index of the tau where the log-log slope is nearest ``slope`` (within 0.25)."""
    if taus.size < 3:
        return None
    s = np.diff(np.log10(dev)) / np.diff(np.log10(taus))
    k = int(np.argmin(np.abs(s - slope)))
    return k if abs(s[k] - slope) < 0.25 else None


def allan(x: np.ndarray, rate_hz: float) -> dict[str, Any]:
    """Overlapping Allan deviation (allantools) of each column of ``x`` and the noise terms
    read off it (IEEE Std 952): random walk N = sigma(tau) sqrt(tau) on the -1/2 slope
    (its value at tau = 1 s), bias instability B = min sigma / 0.664 (flat part), rate
    random walk K = sigma(tau) sqrt(3 / tau) on the +1/2 slope (None when the record is
    too short to show it)."""
    import allantools

    out: dict[str, Any] = {"taus": [], "adev": [], "random_walk": [], "bias_instability": [],
                           "rate_random_walk": []}
    for ax in range(x.shape[1]):
        taus, adev, _, _ = allantools.oadev(np.asarray(x[:, ax], dtype=float), rate=rate_hz, data_type="freq",
                                            taus="octave")
        ok = adev > 0
        taus, adev = np.asarray(taus)[ok], np.asarray(adev)[ok]
        k = _slope_point(taus, adev, -0.5)
        if k is None:
            k = 0
        n_rw = float(np.exp(np.mean(np.log(adev[: k + 2] * np.sqrt(taus[: k + 2])))))
        kk = _slope_point(taus, adev, 0.5)
        out["taus"].append(taus.tolist())
        out["adev"].append(adev.tolist())
        out["random_walk"].append(n_rw)
        out["bias_instability"].append(float(adev.min() / 0.664))
        out["rate_random_walk"].append(None if kk is None else float(adev[kk + 1] * np.sqrt(3.0 / taus[kk + 1])))
    return out


def load_rest(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, str]:
    """(t, gyro, accel, skipped, source) from a CSV or a .tlog."""
    p = Path(path)
    if p.suffix.lower() == ".tlog":
        from .tlog_input import read_imu

        log = read_imu(p)
        return log.t, log.gyro, log.accel, log.skipped_nan, log.message
    tab = read_csv(p, COLUMNS, min_rows=MIN_SAMPLES, what="rest calibration")
    g = np.column_stack([tab["gx"], tab["gy"], tab["gz"]])
    a = np.column_stack([tab["ax"], tab["ay"], tab["az"]])
    return tab["t"], g, a, tab.skipped_nan, "csv"


def describe(res: ImuResult) -> list[str]:
    f = lambda v, s=1.0: "[" + ", ".join(f"{x * s:+.4g}" for x in v) + "]"
    lines = [f"IMU at rest: {res.samples} samples over {res.duration_s:.1f} s at {res.rate_hz:.4g} Hz "
             f"({res.skipped_nan} NaN rows skipped), tilt {res.tilt_deg:.2f} deg",
             f"  gyro bias        {f(res.gyro_bias)} rad/s   (eq 4.6)",
             f"  accel bias       {f(res.accel_bias)} m/s^2   (gravity {res.gravity:.5g} removed "
             f"{'on z' if res.level == 'z' else 'along the measured level'})",
             f"  gyro noise std   {f(res.gyro_noise_std)} rad/s   (eq 4.7)",
             f"  accel noise std  {f(res.accel_noise_std)} m/s^2"]
    if res.allan is not None:
        for key, unit, rw in (("gyro", "rad/s", "angle random walk"), ("accel", "m/s^2", "velocity random walk")):
            a = res.allan[key]
            lines.append(f"  {key} {rw} {f(a['random_walk'])} {unit}/sqrt(Hz), bias instability "
                         f"{f(a['bias_instability'])} {unit}")
    lines += [f"  warning: {w}" for w in res.warnings]
    return lines
