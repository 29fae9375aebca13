"""Magnetometer hard- and soft-iron calibration by an ellipsoid fit.

Model: raw = D b + offset, with b the Earth's field in the body frame (|b| constant
as the vehicle turns), D the soft-iron distortion, offset the hard iron. The raw
samples then lie on the ellipsoid (raw - offset)^T A (raw - offset) = 1 with
A = (D D^T)^-1 / |b|^2. A general quadric is fitted by algebraic least squares
(the right singular vector of the smallest singular value, data centred and scaled
first for conditioning); offset is its centre and
    soft_iron = R A^(1/2)          (symmetric square root)
so that calibrated = soft_iron @ (raw - offset) lies on a sphere of radius R: the
ellipsoid's geometric-mean radius (keeps the sensor's scale), or the local field
given by the user. Coverage: the share of 100 evenly spread directions with a
sample near them; a fit from a thin band of directions is ill-posed.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import InputError
from .csv_input import Column, read_csv

__all__ = ["COLUMNS", "UNITS", "MagResult", "fit", "coverage", "load_mag", "describe"]

UNITS = {"T": 1.0, "uT": 1e-6, "gauss": 1e-4, "mgauss": 1e-7, "nT": 1e-9}
COLUMNS = (Column("t", (("t_s", 1.0, "s"),), required=False),) + tuple(
    Column(n, ((n, 1.0, "T (or --unit)"),)) for n in ("mx", "my", "mz"))
MIN_SAMPLES = 20
COVERAGE_WARN = 0.8     # share of the directions (_DIRS) with samples
COVERAGE_MIN = 0.3      # below: refused
PLANE_RATIO = 0.05      # smallest / largest spread of the samples: a plane, refused
COVER_CAP_DEG = 18.0    # a direction is covered when a sample lies within this angle of it


def _fibonacci(n: int) -> np.ndarray:
    """n nearly uniform unit vectors (Fibonacci lattice)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (3.0 - np.sqrt(5.0)) * k
    r = np.sqrt(1.0 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


_DIRS = _fibonacci(100)


@dataclass
class MagResult:
    offset: np.ndarray
    soft_iron: np.ndarray
    radius: float
    raw: np.ndarray
    calibrated: np.ndarray
    coverage: float
    skipped_nan: int = 0
    warnings: list[str] = field(default_factory=list)

    @staticmethod
    def spread(x: np.ndarray) -> float:
        n = np.linalg.norm(x, axis=1)
        return float(n.std() / n.mean())

    def to_dict(self) -> dict[str, Any]:
        nb, na = np.linalg.norm(self.raw, axis=1), np.linalg.norm(self.calibrated, axis=1)
        return {"offset": self.offset.tolist(), "soft_iron": self.soft_iron.tolist(),
                "field_norm": self.radius,
                "norm_mean_before": float(nb.mean()), "norm_mean_after": float(na.mean()),
                "spread_before": self.spread(self.raw), "spread_after": self.spread(self.calibrated),
                "coverage": self.coverage, "samples": int(self.raw.shape[0]), "skipped_nan": self.skipped_nan,
                "units": {"offset": "T", "field_norm": "T", "soft_iron": "1",
                          "spread_before": "std/mean of |field|", "spread_after": "std/mean of |field|"},
                "warnings": self.warnings}


def coverage(directions: np.ndarray) -> float:
    """Share of 100 evenly spread directions with a sample within COVER_CAP_DEG of them."""
    u = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    near = (u @ _DIRS.T) >= np.cos(np.radians(COVER_CAP_DEG))
    return float(np.count_nonzero(near.any(axis=0)) / _DIRS.shape[0])


def _sqrtm_sym(A: np.ndarray) -> np.ndarray:
    ev, V = np.linalg.eigh(A)
    return (V * np.sqrt(ev)) @ V.T


def fit(raw, field_norm: float | None = None, skipped_nan: int = 0) -> MagResult:
    x = np.asarray(raw, dtype=float)
    if x.ndim != 2 or x.shape[1] != 3:
        raise InputError("magnetometer samples must be n x 3")
    if x.shape[0] < MIN_SAMPLES:
        raise InputError(f"too few samples: {x.shape[0]}; the ellipsoid fit needs at least {MIN_SAMPLES}")
    mu = x.mean(axis=0)
    sv = np.linalg.svd(x - mu, compute_uv=False)
    if sv[2] < PLANE_RATIO * sv[0]:
        raise InputError("the samples span a plane (the vehicle was turned about one axis only): turn it through "
                         "every orientation, nose up and down and on each side")
    s = float(np.sqrt(np.mean(np.sum((x - mu) ** 2, axis=1))))
    y = (x - mu) / s
    X, Y, Z = y.T
    Dm = np.column_stack([X * X, Y * Y, Z * Z, 2 * Y * Z, 2 * X * Z, 2 * X * Y, 2 * X, 2 * Y, 2 * Z, np.ones_like(X)])
    v = np.linalg.svd(Dm, full_matrices=False)[2][-1]
    a, b, c, f, g, h, p, q, r, d = v
    M = np.array([[a, h, g], [h, b, f], [g, f, c]])
    nvec = np.array([p, q, r])
    try:
        o = -np.linalg.solve(M, nvec)
    except np.linalg.LinAlgError:
        raise InputError("the samples do not determine an ellipsoid (degenerate fit): cover more orientations") from None
    k = float(o @ M @ o - d)
    A = M / k
    ev = np.linalg.eigvalsh(A)
    if not np.all(ev > 0):
        raise InputError("the fitted surface is not an ellipsoid: the samples are too noisy or cover too few "
                         "orientations")
    offset = mu + s * o
    A = A / (s * s)
    radius = float(field_norm) if field_norm else float(np.prod(np.linalg.eigvalsh(A)) ** (-1.0 / 6.0))
    W = radius * _sqrtm_sym(A)
    cal = (x - offset) @ W.T
    cov = coverage(cal)
    warnings = []
    if cov < COVERAGE_MIN:
        raise InputError(f"the samples cover {cov * 100:.0f} % of the sphere of directions (under "
                         f"{COVERAGE_MIN * 100:.0f} %): turn the vehicle through every orientation")
    if cov < COVERAGE_WARN:
        warnings.append(f"the samples cover only {cov * 100:.0f} % of the sphere of directions: the soft-iron "
                        "matrix is poorly determined; turn the vehicle through more orientations")
    return MagResult(offset, W, radius, x, cal, cov, skipped_nan, warnings)


def load_mag(path: str | Path, unit: str = "T") -> tuple[np.ndarray, int, str]:
    """(n x 3 field [T], skipped rows, source) from a CSV (``unit``) or a .tlog."""
    p = Path(path)
    if p.suffix.lower() == ".tlog":
        from .tlog_input import read_imu

        log = read_imu(p)
        return log.mag, log.skipped_nan, log.message
    if unit not in UNITS:
        raise InputError(f"unknown unit {unit!r}; one of {', '.join(UNITS)}")
    tab = read_csv(p, COLUMNS, min_rows=MIN_SAMPLES, what="the magnetometer fit")
    x = np.column_stack([tab["mx"], tab["my"], tab["mz"]]) * UNITS[unit]
    med = float(np.median(np.linalg.norm(x, axis=1)))
    if not 1e-6 < med < 1e-3:
        raise InputError(f"{p}: the field magnitude is {med:.3g} T, not the Earth's (25-65 uT) plus hard iron: "
                         f"give the unit of mx my mz with --unit ({', '.join(UNITS)})")
    return x, tab.skipped_nan, "csv"


def describe(res: MagResult) -> list[str]:
    d = res.to_dict()
    rows = "\n".join("    [" + ", ".join(f"{v: .5f}" for v in row) + "]" for row in res.soft_iron)
    lines = [f"magnetometer: {d['samples']} samples ({res.skipped_nan} NaN rows skipped), "
             f"coverage {res.coverage * 100:.0f} % of the directions",
             f"  offset (hard iron) [{', '.join(f'{v * 1e6:+.3f}' for v in res.offset)}] uT",
             "  soft_iron (calibrated = soft_iron @ (raw - offset)):", rows,
             f"  field norm {d['norm_mean_before'] * 1e6:.2f} uT spread {d['spread_before'] * 100:.2f} % before, "
             f"{d['norm_mean_after'] * 1e6:.2f} uT spread {d['spread_after'] * 100:.3f} % after"]
    lines += [f"  warning: {w}" for w in res.warnings]
    return lines
