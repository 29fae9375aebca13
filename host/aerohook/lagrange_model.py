"""The thesis's Euler-Lagrange model of the UAM (section 3.3) through the C core.

Thin wrappers over shared_c's ah_lagrange (ah_lagrange.h), in the generalized
coordinates of eq 3.46 and SPEC section 3:

    xi      = [r_W (3), q = [w, x, y, z] (4), theta (2)]      (9)
    xi_dot  = [v_W (3), q_dot (4), theta_dot (2)]             (9, q . q_dot = 0)
    u_B     = [f_t (3, body frame), tau_t (3, body frame), tau_J (2)]

``lagrange`` is the constrained forward dynamics (eqs 3.72, 3.76-3.79), gravity
inside, rotors/drag/friction only through u_B; ``lagrange_inverse`` the constrained
inverse dynamics (eq 3.77). ``v`` is the arbitrary positive scalar of eq 3.55: the
motion does not depend on it, M and C do. ``params`` is an ``aerohook.params.Params``
(its C struct is built once and cached on it) or a dict for ``Params.from_dict``.
"""
from __future__ import annotations

import weakref
from typing import Any

import numpy as np

from .core.ffi import check, ffi, lib
from .params import Params

__all__ = ["lagrange", "lagrange_inverse", "mass_matrix", "mass_matrix_derivative", "coriolis",
           "gravity_vector", "energy", "force_map"]

_VEHICLES: "weakref.WeakKeyDictionary[Params, Any]" = weakref.WeakKeyDictionary()


def _vehicle(params: Params | dict) -> Any:
    """``ah_vehicle_t *`` for ``params``, cached per Params object."""
    if not isinstance(params, Params):
        return Params.from_dict(params).to_c()  # a dict cannot be cached: build afresh
    hit = _VEHICLES.get(params)
    if hit is None:
        hit = _VEHICLES[params] = params.to_c()
    return hit


def _vec(x, n: int, name: str) -> np.ndarray:
    a = np.ascontiguousarray(x, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
    return a


def _p(a: np.ndarray):
    return ffi.from_buffer("double[]", a)


def _v(v: float) -> float:
    return float(v)


def lagrange(params: Params | dict, xi, xi_dot, u_B, v: float = 1.0) -> np.ndarray:
    """Constrained forward dynamics: xi_ddot, shape (9,). Needs v > 0."""
    out = np.empty(9)
    check(lib.ah_lagrange_fd(_vehicle(params), _v(v), _p(_vec(xi, 9, "xi")), _p(_vec(xi_dot, 9, "xi_dot")),
                             _p(_vec(u_B, 8, "u_B")), _p(out)), "lagrange")
    return out


def lagrange_inverse(params: Params | dict, xi, xi_dot, xi_ddot, v: float = 1.0) -> np.ndarray:
    """Constrained inverse dynamics (eq 3.77): the u_B producing xi_ddot, shape (8,)."""
    out = np.empty(8)
    check(lib.ah_lagrange_id(_vehicle(params), _v(v), _p(_vec(xi, 9, "xi")), _p(_vec(xi_dot, 9, "xi_dot")),
                             _p(_vec(xi_ddot, 9, "xi_ddot")), _p(out)), "lagrange_inverse")
    return out


def mass_matrix(params: Params | dict, xi, v: float = 1.0) -> np.ndarray:
    """M(xi) = J^T M_L J of eq 3.59, shape (9, 9)."""
    out = np.empty(81)
    check(lib.ah_lagrange_mass(_vehicle(params), _v(v), _p(_vec(xi, 9, "xi")), _p(out)), "mass_matrix")
    return out.reshape(9, 9)


def mass_matrix_derivative(params: Params | dict, xi, v: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """(M, dM) with dM[k] = dM/dxi_k exact (dual numbers), shapes (9, 9) and (9, 9, 9)."""
    m = np.empty(81)
    dm = np.empty(729)
    check(lib.ah_lagrange_mass_deriv(_vehicle(params), _v(v), _p(_vec(xi, 9, "xi")), _p(m), _p(dm)),
          "mass_matrix_derivative")
    return m.reshape(9, 9), dm.reshape(9, 9, 9)


def coriolis(params: Params | dict, xi, xi_dot, v: float = 1.0) -> np.ndarray:
    """C(xi, xi_dot) from the Christoffel symbols of M (eq 3.60, sign corrected), (9, 9)."""
    out = np.empty(81)
    check(lib.ah_lagrange_terms(_vehicle(params), _v(v), _p(_vec(xi, 9, "xi")), _p(_vec(xi_dot, 9, "xi_dot")),
                                ffi.NULL, _p(out), ffi.NULL), "coriolis")
    return out.reshape(9, 9)


def gravity_vector(params: Params | dict, xi) -> np.ndarray:
    """g(xi) = grad E_pot (eq 3.61), shape (9,)."""
    out = np.empty(9)
    check(lib.ah_lagrange_terms(_vehicle(params), 1.0, _p(_vec(xi, 9, "xi")), ffi.NULL, ffi.NULL, ffi.NULL,
                                _p(out)), "gravity_vector")
    return out


def energy(params: Params | dict, xi, xi_dot, v: float = 1.0) -> tuple[float, float]:
    """(kinetic, potential) energy [J] of eqs 3.52-3.53."""
    ek = ffi.new("double *")
    ep = ffi.new("double *")
    check(lib.ah_lagrange_energy(_vehicle(params), _v(v), _p(_vec(xi, 9, "xi")), _p(_vec(xi_dot, 9, "xi_dot")),
                                 ek, ep), "energy")
    return float(ek[0]), float(ep[0])


def force_map(xi) -> np.ndarray:
    """M_F of eq 3.63, shape (9, 8): f_xi = M_F u_B."""
    out = np.empty(72)
    check(lib.ah_lagrange_force_map(_p(_vec(xi, 9, "xi")), _p(out)), "force_map")
    return out.reshape(9, 8)
