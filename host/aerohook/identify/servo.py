"""Servo torque constant and deadband from a current-torque curve (thesis 4.3).

eq 3.39  tau_m = k_m i_a                      (line through the origin)
eq 4.4   tau_m = k_m i_a + iota               (affine, iota < 0: a deadband)
eq 4.5   tau_m = max(0, k_m i_a + iota)       (clipped: no negative torque)

The deadband model is fitted as the clipped model of eq 4.5, not as a line through
every point: where k_m i + iota <= 0 the model is 0 whatever k_m and iota are, so
the least-squares optimum is the affine fit over the points the model predicts
positive. An active-set iteration finds it (start: the clearly positive torques;
refit; re-select; until the set stops changing), so the zero-torque points of the
deadband do not flatten the slope as they would in a plain affine fit.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import InputError
from .csv_input import Column, read_csv
from .fits import Fit, FitParam, affine, through_origin

__all__ = ["COLUMNS", "ServoResult", "identify", "identify_csv", "describe"]

COLUMNS = (
    Column("current", (("current_A", 1.0, "A"),)),
    Column("torque", (("torque_Nm", 1.0, "N m"),)),
)
MIN_POINTS = 4


@dataclass
class ServoResult:
    current: np.ndarray
    torque: np.ndarray
    linear: Fit            # eq 3.39
    deadband: Fit          # eq 4.4 over the active points
    active: np.ndarray     # points where k_m i + iota > 0
    rmse_deadband: float   # eq 4.5 over all points
    rows: int
    skipped_nan: int
    iterations: int

    k_m = FitParam("deadband", 0)   # float, eq 4.4
    iota = FitParam("deadband", 1)  # float

    def to_dict(self) -> dict[str, Any]:
        return {
            "k_m": self.k_m, "iota": self.iota,
            "rmse_deadband": self.rmse_deadband,
            "k_m_linear": float(self.linear.params[0]), "rmse_linear": self.linear.rmse,
            "std_err": {"k_m": float(self.deadband.std_err[0]), "iota": float(self.deadband.std_err[1]),
                        "k_m_linear": float(self.linear.std_err[0])},
            "deadband_current_A": max(0.0, -self.iota / self.k_m),
            "units": {"k_m": "N m/A", "iota": "N m", "rmse_deadband": "N m", "rmse_linear": "N m"},
            "points": self.rows, "points_in_deadband": int((~self.active).sum()), "skipped_nan": self.skipped_nan,
        }


def clipped(k_m: float, iota: float, current) -> np.ndarray:
    """eq 4.5."""
    return np.maximum(0.0, k_m * np.asarray(current, dtype=float) + iota)


def identify(current, torque, skipped_nan: int = 0) -> ServoResult:
    i = np.asarray(current, dtype=float)
    t = np.asarray(torque, dtype=float)
    if i.size < MIN_POINTS:
        raise InputError(f"too few points: {i.size}; the servo fit needs at least {MIN_POINTS}")
    if np.any(i < 0):
        raise InputError("negative currents: give current_A and torque_Nm as magnitudes of one direction")
    linear = through_origin(i, t)  # eq 3.39
    active = t > 0.05 * float(np.max(np.abs(t)))
    for it in range(1, 101):
        if active.sum() < 3 or np.unique(i[active]).size < 2:
            raise InputError(f"only {int(active.sum())} points with positive torque: the deadband fit needs 3 at "
                             "2 currents or more")
        fit = affine(i[active], t[active])  # eq 4.4 where eq 4.5 is not clipped
        new = fit.params[0] * i + fit.params[1] > 0.0
        if np.array_equal(new, active):
            break
        active = new
    if not fit.params[0] > 0:
        raise InputError(f"the fitted k_m is {fit.params[0]:.4g}, not positive: check the columns")
    r = t - clipped(fit.params[0], fit.params[1], i)
    return ServoResult(i, t, linear, fit, active, float(np.sqrt(np.mean(r * r))), int(i.size), skipped_nan, it)


def identify_csv(path: str | Path) -> ServoResult:
    tab = read_csv(path, COLUMNS, min_rows=MIN_POINTS, what="a servo fit")
    return identify(tab["current"], tab["torque"], tab.skipped_nan)


def describe(res: ServoResult) -> list[str]:
    d = res.to_dict()
    se = d["std_err"]
    return [
        f"servo fit over {res.rows} points ({res.skipped_nan} NaN rows skipped, "
        f"{d['points_in_deadband']} in the deadband)",
        f"  eq 3.39  k_m = {d['k_m_linear']:.5g} +- {se['k_m_linear']:.2g} N m/A, RMSE {res.linear.rmse:.4g} N m",
        f"  eq 4.5   k_m = {res.k_m:.5g} +- {se['k_m']:.2g} N m/A, iota = {res.iota:+.4g} +- {se['iota']:.2g} N m, "
        f"RMSE {res.rmse_deadband:.4g} N m (no torque below {d['deadband_current_A']:.3g} A)",
    ]
