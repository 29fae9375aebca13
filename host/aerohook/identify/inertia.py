"""Mass, centre of mass and inertia of a body from its CAD parts (thesis 4.1).

Each part: mass m_i, CoM c_i in the assembly frame, inertia Phi_i about its own CoM
in its own frame, orientation rpy (part -> assembly, R = Rz(yaw) Ry(pitch) Rx(roll)).

eq 4.2  Phi_i'' = R_i Phi_i R_i^T                 (rotate into the assembly axes)
eq 4.1  + m_i (d_i^T d_i I_3 - d_i d_i^T)          (parallel axis, d_i = c_i - c)
eq 4.3  Phi = sum_i ...                            about the assembly CoM c

The thesis writes the translation before the rotation; the shift vector is known in
the assembly frame, so the part's tensor is rotated first and then shifted (the two
orders agree only when the part's axes are already the assembly's).
A tensor is physical when it is symmetric, positive definite and its principal
moments obey the triangle inequality (each <= the sum of the other two); every part
and the result are checked. A part with an all-zero tensor is a point mass.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import InputError
from .toml_input import read_toml

__all__ = ["Part", "InertiaResult", "rpy_matrix", "check_tensor", "combine", "load_parts", "describe"]

BODIES = ("base", "link1", "link2")


@dataclass
class Part:
    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    rpy: np.ndarray


@dataclass
class InertiaResult:
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    parts: list[Part]
    body: str | None = None

    def to_dict(self) -> dict[str, Any]:
        ev, vec = np.linalg.eigh(self.inertia)
        return {"mass": self.mass, "com": self.com.tolist(), "inertia_com": self.inertia.tolist(),
                "principal_moments": ev.tolist(), "principal_axes": vec.T.tolist(),
                "body": self.body, "parts": len(self.parts),
                "units": {"mass": "kg", "com": "m", "inertia_com": "kg m^2"}}


def rpy_matrix(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) of a CAD part's (roll, pitch, yaw) [rad]."""
    from .. import rotation

    return rotation.euler_matrix([float(v) for v in rpy])


def check_tensor(J: np.ndarray, what: str, allow_zero: bool = False) -> None:
    """InputError unless J is a physical inertia tensor (symmetric, PD, triangle inequality)."""
    if J.shape != (3, 3) or not np.all(np.isfinite(J)):
        raise InputError(f"{what}: inertia must be a 3x3 matrix of finite numbers")
    scale = float(np.max(np.abs(J)))
    if allow_zero and scale == 0.0:
        return
    if not np.allclose(J, J.T, rtol=0.0, atol=1e-9 * scale):
        raise InputError(f"{what}: inertia is not symmetric")
    ev = np.linalg.eigvalsh(0.5 * (J + J.T))
    if not ev[0] > 1e-12 * scale:
        raise InputError(f"{what}: inertia is not positive definite (principal moments {', '.join(f'{v:.3g}' for v in ev)})")
    tol = 1e-9 * scale
    if ev[2] > ev[0] + ev[1] + tol:
        raise InputError(f"{what}: principal moments {ev[0]:.3g}, {ev[1]:.3g}, {ev[2]:.3g} violate the triangle "
                         "inequality (the largest exceeds the sum of the other two): not a physical body")


def combine(parts: list[Part], body: str | None = None) -> InertiaResult:
    """eq 4.1-4.3 over ``parts``."""
    if not parts:
        raise InputError("no [[parts]] to combine")
    m = float(sum(p.mass for p in parts))
    c = sum(p.mass * p.com for p in parts) / m
    J = np.zeros((3, 3))
    for p in parts:
        R = rpy_matrix(p.rpy)
        d = p.com - c
        J += R @ p.inertia @ R.T                                   # eq 4.2
        J += p.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))  # eq 4.1
    J = 0.5 * (J + J.T)                                            # eq 4.3, symmetric to rounding
    check_tensor(J, "the combined body")
    return InertiaResult(m, c, J, parts, body)


def _vec(v: Any, n: int, what: str) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be {n} numbers") from None
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise InputError(f"{what} must be {n} finite numbers")
    return a


def load_parts(path: str | Path) -> tuple[list[Part], str | None]:
    """The [[parts]] of a TOML file (and its optional top-level ``body`` name)."""
    p = Path(path)
    raw = read_toml(p)
    body = raw.get("body")
    if body is not None and body not in BODIES:
        raise InputError(f"{p}: body = {body!r}; expected one of {', '.join(BODIES)}")
    items = raw.get("parts")
    if not isinstance(items, list) or not items:
        raise InputError(f"{p}: no [[parts]] tables; each needs name, mass [kg], com [m, 3], "
                         "inertia [kg m^2, 3x3 about the part CoM], optional rpy [rad, 3]")
    parts = []
    for k, it in enumerate(items):
        name = str(it.get("name", f"part {k + 1}"))
        what = f"{p}: part {name!r}"
        missing = [key for key in ("mass", "com", "inertia") if key not in it]
        if missing:
            raise InputError(f"{what}: missing {', '.join(missing)} (expected name, mass [kg], com [m, 3], "
                             "inertia [kg m^2, 3x3], optional rpy [rad, 3])")
        try:
            mass = float(it["mass"])
        except (TypeError, ValueError):
            raise InputError(f"{what}: mass must be a number") from None
        if not (math.isfinite(mass) and mass > 0):
            raise InputError(f"{what}: mass must be > 0 kg, got {it['mass']!r}")
        try:
            J = np.asarray(it["inertia"], dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{what}: inertia must be a 3x3 matrix of numbers") from None
        check_tensor(J, what, allow_zero=True)
        parts.append(Part(name, mass, _vec(it["com"], 3, f"{what}: com"), J,
                          _vec(it.get("rpy", [0.0, 0.0, 0.0]), 3, f"{what}: rpy")))
    return parts, body


def describe(res: InertiaResult) -> list[str]:
    J = res.inertia
    ev = np.linalg.eigvalsh(J)
    rows = "\n".join("    [" + ", ".join(f"{v: .6e}" for v in row) + "]" for row in J)
    return [f"{res.body or 'body'} from {len(res.parts)} parts (eq 4.1-4.3)",
            f"  mass {res.mass:.6g} kg, CoM [{', '.join(f'{v:.6g}' for v in res.com)}] m",
            "  inertia about the CoM [kg m^2]:", rows,
            f"  principal moments {', '.join(f'{v:.4e}' for v in ev)} kg m^2"]
