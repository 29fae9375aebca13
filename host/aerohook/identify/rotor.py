"""Rotor constants from thrust-stand data (thesis 4.2).

eq 3.24  omega = k_r u            (u the throttle in percent, 0..100)
eq 3.23  f     = k_t omega^2
eq 3.27  tau   = k_tau omega^2    (eq 3.26 without the rotor-inertia term: the stand
                                    is read at steady speed)
k_r is fitted through the origin against the throttle, k_t and k_tau against the
MEASURED speed (so throttle-to-speed errors do not leak into them). Each fit reports
its RMSE, the standard error of its constant and the residual pattern over four
equal throttle bands: the thesis saw the top of the range fit worse, the report
says in which band the fit is worst.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import InputError
from .csv_input import G0, Column, Table, read_csv
from .fits import Fit, FitParam, through_origin

__all__ = ["COLUMNS", "RotorResult", "identify", "identify_csv"]

COLUMNS = (
    Column("throttle_pct", (("throttle_pct", 1.0, "% 0..100"),)),
    Column("omega", (("omega_rad_s", 1.0, "rad/s"), ("rpm", 2.0 * math.pi / 60.0, "rev/min"))),
    Column("thrust", (("thrust_N", 1.0, "N"), ("thrust_g", G0 * 1e-3, "g"), ("thrust_kgf", G0, "kgf"))),
    Column("torque", (("torque_Nm", 1.0, "N m"),), required=False),
)
MIN_POINTS = 5      # spinning rows
MIN_THROTTLES = 3   # distinct throttle settings
N_BANDS = 4


@dataclass
class RotorResult:
    throttle: np.ndarray
    omega: np.ndarray
    thrust: np.ndarray
    torque: np.ndarray | None
    fit_kr: Fit
    fit_kt: Fit
    fit_ktau: Fit | None
    bands: dict[str, list[dict[str, Any]]]
    rows: int
    skipped_nan: int
    stopped: int

    k_r = FitParam("fit_kr", 0)        # float
    k_t = FitParam("fit_kt", 0)        # float
    k_tau = FitParam("fit_ktau", 0)    # float, None without a torque column

    def worst_band(self, key: str) -> dict[str, Any] | None:
        b = [x for x in self.bands.get(key, []) if x["n"] > 0]
        return max(b, key=lambda x: x["rmse"]) if b else None

    def to_dict(self) -> dict[str, Any]:
        ft = self.fit_ktau
        # eq 3.24 into eq 3.23: thrust predicted from the throttle alone (thesis Fig 4.2)
        f_u = self.k_t * (self.k_r * self.throttle) ** 2
        d: dict[str, Any] = {
            "k_r": self.k_r, "k_t": self.k_t, "k_tau": self.k_tau,
            "rmse_k_r": self.fit_kr.rmse, "rmse_k_t": self.fit_kt.rmse,
            "rmse_k_tau": None if ft is None else ft.rmse,
            "std_err": {"k_r": float(self.fit_kr.std_err[0]), "k_t": float(self.fit_kt.std_err[0]),
                        "k_tau": None if ft is None else float(ft.std_err[0])},
            "rmse_thrust_from_throttle": float(np.sqrt(np.mean((self.thrust - f_u) ** 2))),
            "units": {"k_r": "rad/s per %", "k_t": "N s^2/rad^2", "k_tau": "N m s^2/rad^2",
                      "rmse_k_r": "rad/s", "rmse_k_t": "N", "rmse_k_tau": "N m"},
            "residual_bands": self.bands,
            "worst_band": {k: self.worst_band(k) for k in self.bands},
            "points": self.rows, "skipped_nan": self.skipped_nan, "stopped": self.stopped,
        }
        return d


def _bands(u: np.ndarray, r: np.ndarray, lo: float, hi: float) -> list[dict[str, Any]]:
    edges = np.linspace(lo, hi, N_BANDS + 1)
    out = []
    for k in range(N_BANDS):
        m = (u >= edges[k]) & ((u < edges[k + 1]) if k < N_BANDS - 1 else (u <= edges[k + 1]))
        rr = r[m]
        out.append({"throttle_pct": [float(edges[k]), float(edges[k + 1])], "n": int(m.sum()),
                    "rmse": float(np.sqrt(np.mean(rr * rr))) if rr.size else 0.0,
                    "mean": float(np.mean(rr)) if rr.size else 0.0})
    return out


def identify(throttle, omega, thrust, torque=None, skipped_nan: int = 0) -> RotorResult:
    """Fits eq 3.24, 3.23 and (with torques) 3.27; arrays in SI (throttle in %)."""
    u = np.asarray(throttle, dtype=float)
    w = np.asarray(omega, dtype=float)
    f = np.asarray(thrust, dtype=float)
    tq = None if torque is None else np.asarray(torque, dtype=float)
    if np.any(u < 0) or np.any(u > 100):
        raise InputError(f"throttle_pct must lie in 0..100 %, got {u.min():g}..{u.max():g}")
    if np.any(w < 0):
        raise InputError("negative rotor speeds: give omega_rad_s / rpm as magnitudes")
    # a rotor below its ESC's start-up throttle does not spin: such rows say nothing about k_r
    spin = w > 0
    stopped = int((~spin).sum())
    u, w, f = u[spin], w[spin], f[spin]
    tq = None if tq is None else tq[spin]
    if u.size < MIN_POINTS or np.unique(u).size < MIN_THROTTLES:
        raise InputError(f"too few points: {u.size} rows with a spinning rotor at {np.unique(u).size} throttle "
                         f"settings; the fits need at least {MIN_POINTS} rows at {MIN_THROTTLES} settings")
    fit_kr = through_origin(u, w)          # eq 3.24
    fit_kt = through_origin(w * w, f)      # eq 3.23
    fit_ktau = None if tq is None else through_origin(w * w, tq)  # eq 3.27
    for name, fit in (("k_r", fit_kr), ("k_t", fit_kt), ("k_tau", fit_ktau)):
        if fit is not None and not fit.params[0] > 0:
            raise InputError(f"the fitted {name} is {fit.params[0]:.4g}, not positive: check signs and columns")
    lo, hi = float(u.min()), float(u.max())
    bands = {"k_r": _bands(u, fit_kr.residuals, lo, hi), "k_t": _bands(u, fit_kt.residuals, lo, hi)}
    if fit_ktau is not None:
        bands["k_tau"] = _bands(u, fit_ktau.residuals, lo, hi)
    return RotorResult(u, w, f, tq, fit_kr, fit_kt, fit_ktau, bands, int(u.size), skipped_nan, stopped)


def identify_csv(path: str | Path) -> RotorResult:
    t: Table = read_csv(path, COLUMNS, min_rows=MIN_POINTS, what="a rotor fit")
    return identify(t["throttle_pct"], t["omega"], t["thrust"], t.columns.get("torque"), t.skipped_nan)


def describe(res: RotorResult) -> list[str]:
    """The human summary the CLI prints."""
    d = res.to_dict()
    se = d["std_err"]
    lines = [
        f"rotor fit over {res.rows} points ({res.skipped_nan} NaN rows skipped, {res.stopped} with the rotor stopped)",
        f"  k_r   = {res.k_r:.5g} +- {se['k_r']:.2g} rad/s per %      (eq 3.24)  RMSE {res.fit_kr.rmse:.4g} rad/s",
        f"  k_t   = {res.k_t:.5g} +- {se['k_t']:.2g} N s^2/rad^2  (eq 3.23)  RMSE {res.fit_kt.rmse:.4g} N",
    ]
    if res.fit_ktau is not None:
        lines.append(f"  k_tau = {res.k_tau:.5g} +- {se['k_tau']:.2g} N m s^2/rad^2 (eq 3.27)  "
                     f"RMSE {res.fit_ktau.rmse:.4g} N m")
    else:
        lines.append("  k_tau: no torque_Nm column, not fitted")
    for key, unit in (("k_r", "rad/s"), ("k_t", "N"), ("k_tau", "N m")):
        w = d["worst_band"].get(key)
        if w:
            lo, hi = w["throttle_pct"]
            lines.append(f"  {key} fits worst at {lo:.0f}-{hi:.0f} % throttle: RMSE {w['rmse']:.3g} {unit}, "
                         f"mean residual {w['mean']:+.3g} {unit}")
    return lines
