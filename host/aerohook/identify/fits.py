"""Least-squares line fits with their RMSE and parameter standard errors.

Small closed forms (numpy only) shared by the rotor and servo identification: a
line through the origin (eq 3.23, 3.24, 3.27, 3.39) and an affine line (eq 4.4).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Fit", "FitParam", "through_origin", "affine"]


@dataclass
class Fit:
    params: np.ndarray      # fitted parameters
    std_err: np.ndarray     # their standard errors (residual variance with n - p dof)
    residuals: np.ndarray   # y - model(x) on the fitted points
    rmse: float             # sqrt(mean(residual^2))


class FitParam:
    """A read-only attribute that is one fitted parameter of a result's Fit field:
    ``k_m = FitParam("deadband", 0)`` reads ``float(self.deadband.params[0])``
    (None while that field is None: a fit the data did not allow)."""

    def __init__(self, fit_field: str, index: int):
        self.fit_field, self.index = fit_field, index

    def __get__(self, obj: object, owner: type | None = None):
        if obj is None:
            return self
        fit = getattr(obj, self.fit_field)
        return None if fit is None else float(fit.params[self.index])


def through_origin(x: np.ndarray, y: np.ndarray) -> Fit:
    """y = k x: k = sum(x y) / sum(x^2)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    sxx = float(np.dot(x, x))
    k = float(np.dot(x, y)) / sxx
    r = y - k * x
    dof = max(1, x.size - 1)
    se = float(np.sqrt(np.dot(r, r) / dof / sxx))
    return Fit(np.array([k]), np.array([se]), r, float(np.sqrt(np.mean(r * r))))


def affine(x: np.ndarray, y: np.ndarray) -> Fit:
    """y = a x + b by linear least squares; params [a, b]."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    A = np.column_stack([x, np.ones_like(x)])
    sol, *_ = np.linalg.lstsq(A, y, rcond=None)
    r = y - A @ sol
    dof = max(1, x.size - 2)
    cov = np.linalg.inv(A.T @ A) * (np.dot(r, r) / dof)
    return Fit(sol, np.sqrt(np.diag(cov)), r, float(np.sqrt(np.mean(r * r))))
