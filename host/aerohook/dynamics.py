"""Rigid-body dynamics and kinematics of the UAM through the C core.

Thin wrappers over shared_c's ah_aba / ah_rnea / ah_mass_matrix (Featherstone's
recursive algorithms, ah_dynamics.h) and ah_kinematics (thesis 3.2-3.3), in SPEC's
conventions:

    xi     = [r_W (3), q = [w, x, y, z] (4), theta (2)]
    nu     = [v_W (3, world velocity of the base CoM), omega_B (3), theta_dot (2)]
    u_B    = [f_t (3, body frame, at the base CoM), tau_t (3, body frame), tau_J (2)]
    nu_dot = [a_W (3), omega_dot_B (3), theta_ddot (2)]

Gravity is inside; rotors, drag and friction enter through u_B only. ``params`` is an
``aerohook.params.Params`` (its C structs are built once and cached on it) or a dict
accepted by ``Params.from_dict``.
"""
from __future__ import annotations

import weakref
from typing import Any

import numpy as np

from .core.ffi import check, ffi, lib
from .params import Params

__all__ = ["aba", "lagrange", "rnea", "mass_matrix", "kinematics", "frames", "step", "xi_dot_from_nu",
           "nu_dot_from_xi_ddot", "model_of", "aba_batch", "rnea_batch", "mass_matrix_batch"]

_MODELS: "weakref.WeakKeyDictionary[Params, tuple[Any, Any]]" = weakref.WeakKeyDictionary()

# Per-call fast path (aerohook._fastcall): float64 numpy arguments go straight into
# the C core, on the model built once per Params object. _FAST maps id(params) to
# that model's address; a weakref finalizer drops the entry with its Params (so an
# id in it always belongs to a live Params). The first call for a Params, and any
# call the fast path refuses (lists, other dtypes or shapes, a C error status),
# takes the checked cffi path, which builds the entry or says what is wrong.
try:
    from ._fastcall import dyn3 as _dyn3, frames as _frames, mm as _mm
except ImportError:  # pragma: no cover - a build without the extension: the cffi path serves
    _dyn3 = _frames = _mm = None
_FAST: dict[int, int] = {}
_KEEP: dict[int, Any] = {}
_ADDR = {name: int(ffi.cast("uintptr_t", ffi.addressof(lib, name)))
         for name in ("ah_aba_md", "ah_rnea_md", "ah_mass_matrix_md", "ah_frames_md")}
_ABA, _RNEA, _CRBA, _FK = (_ADDR[k] for k in ("ah_aba_md", "ah_rnea_md", "ah_mass_matrix_md", "ah_frames_md"))
_MISS = (KeyError, TypeError, ValueError, RuntimeError)


def _drop(key: int) -> None:
    _FAST.pop(key, None)
    _KEEP.pop(key, None)


def _cache_fast(params: Any) -> None:
    """Put a Params' model into _FAST (a dict has no lasting identity: it is not cached)."""
    if _dyn3 is None or type(params) is not Params or id(params) in _FAST:
        return
    veh, model = model_of(params)
    _KEEP[id(params)] = (veh, model)
    _FAST[id(params)] = int(ffi.cast("uintptr_t", model))
    weakref.finalize(params, _drop, id(params))


def model_of(params: Params | dict) -> tuple[Any, Any]:
    """(ah_vehicle_t *, ah_dyn_model_t *) for ``params``, cached per Params object
    (a plain dict cannot be cached: it is converted and built afresh each call)."""
    if not isinstance(params, Params):
        return _build(Params.from_dict(params))
    hit = _MODELS.get(params)
    if hit is None:
        hit = _MODELS[params] = _build(params)
    return hit


def _build(params: Params) -> tuple[Any, Any]:
    veh = params.to_c()
    model = ffi.new("ah_dyn_model_t *")
    check(lib.ah_dyn_model_from_vehicle(veh, model), "ah_dyn_model_from_vehicle")
    return veh, model


def _vec(x, n: int, name: str) -> np.ndarray:
    a = np.ascontiguousarray(x, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
    return a


def _p(a: np.ndarray):
    return ffi.from_buffer("double[]", a)


def aba(params: Params | dict, xi, nu, u_B) -> np.ndarray:
    """Forward dynamics (articulated-body algorithm): nu_dot, shape (8,)."""
    try:
        return _dyn3(_ABA, _FAST[id(params)], xi, nu, u_B)
    except _MISS:
        _cache_fast(params)
    model = model_of(params)[1]
    out = np.empty(8)
    check(lib.ah_aba_md(model, _p(_vec(xi, 9, "xi")), _p(_vec(nu, 8, "nu")), _p(_vec(u_B, 8, "u_B")), _p(out)),
          "aba")
    return out


def lagrange(params: Params | dict, xi, xi_dot, u_B) -> np.ndarray:
    """The thesis's Euler-Lagrange forward dynamics (SPEC section 6): xi_ddot, shape
    (9,). Forwards to ``aerohook.lagrange_model.lagrange`` (its options live there)."""
    from .lagrange_model import lagrange as _lagrange  # imported late: that module is optional here
    return _lagrange(params, xi, xi_dot, u_B)


def rnea(params: Params | dict, xi, nu, nu_dot) -> np.ndarray:
    """Inverse dynamics (recursive Newton-Euler): the u_B producing nu_dot, shape (8,)."""
    try:
        return _dyn3(_RNEA, _FAST[id(params)], xi, nu, nu_dot)
    except _MISS:
        _cache_fast(params)
    model = model_of(params)[1]
    out = np.empty(8)
    check(lib.ah_rnea_md(model, _p(_vec(xi, 9, "xi")), _p(_vec(nu, 8, "nu")), _p(_vec(nu_dot, 8, "nu_dot")),
                         _p(out)), "rnea")
    return out


def mass_matrix(params: Params | dict, xi) -> np.ndarray:
    """Mass matrix in nu coordinates (8, 8): kinetic energy = 1/2 nu^T M nu; it maps
    nu_dot to the generalized force conjugate to nu, [R(q) f_t; tau_t; tau_J]."""
    try:
        return _mm(_CRBA, _FAST[id(params)], xi)
    except _MISS:
        _cache_fast(params)
    _, model = model_of(params)
    out = np.empty((8, 8))
    check(lib.ah_mass_matrix_md(model, _p(_vec(xi, 9, "xi")), _p(out.reshape(-1))), "mass_matrix")
    return out


def kinematics(params: Params | dict, xi) -> dict[str, np.ndarray]:
    """Frames, CoMs, hook and Jacobians at configuration xi.

    Keys: ``T_W`` (4, 4, 4) and ``T_L0`` (4, 4, 4): frames {L0}={B}, {L1}, {L2}, hook in
    {W} / in {L0}; ``com_W``, ``com_L0`` (3, 3): body CoMs (base, link1, link2);
    ``hook_W``, ``hook_L0`` (3,); ``axis_L0`` (2, 3) joint axes (eq 3.34);
    ``Jt_L0``, ``Jw_L0`` (3, 3, 2): fixed-base body Jacobians (eqs 3.35, 3.38);
    ``Jt_hook_L0`` (3, 2); ``J_xi`` (21, 9): the thesis's system Jacobian (eqs
    3.48-3.50) acting on xi_dot; ``J_nu`` (18, 8): CoM world velocities then body world
    angular velocities from nu; ``J_hook_nu`` (6, 8): [hook velocity; link-2 angular
    velocity] in {W} from nu.
    """
    veh, _ = model_of(params)
    x = _vec(xi, 9, "xi")
    k = ffi.new("ah_kin_t *")
    check(lib.ah_kinematics(veh, _p(x), k), "kinematics")

    def arr(field, shape):
        return np.frombuffer(ffi.buffer(field), dtype=np.float64).reshape(shape).copy()

    out = {
        "T_L0": arr(k.T_L0, (4, 4, 4)), "T_W": arr(k.T_W, (4, 4, 4)),
        "com_L0": arr(k.com_L0, (3, 3)), "com_W": arr(k.com_W, (3, 3)),
        "hook_L0": arr(k.hook_L0, (3,)), "hook_W": arr(k.hook_W, (3,)),
        "axis_L0": arr(k.axis_L0, (2, 3)),
        "Jt_L0": arr(k.Jt_L0, (3, 3, 2)), "Jw_L0": arr(k.Jw_L0, (3, 3, 2)),
        "Jt_hook_L0": arr(k.Jt_hook_L0, (3, 2)),
    }
    j_xi, j_nu, j_hook = np.empty((21, 9)), np.empty((18, 8)), np.empty((6, 8))
    check(lib.ah_system_jacobian_xi(veh, _p(x), _p(j_xi.reshape(-1))), "system_jacobian_xi")
    check(lib.ah_system_jacobian_nu(veh, _p(x), _p(j_nu.reshape(-1))), "system_jacobian_nu")
    check(lib.ah_hook_jacobian_nu(veh, _p(x), _p(j_hook.reshape(-1))), "hook_jacobian_nu")
    out.update(J_xi=j_xi, J_nu=j_nu, J_hook_nu=j_hook)
    return out


def frames(params: Params | dict, xi) -> np.ndarray:
    """Forward kinematics only: the frames {B}, {L1}, {L2} and the hook in {W}, shape
    (4, 4, 4) (``kinematics(...)["T_W"]`` without the Jacobians and copies)."""
    try:
        return _frames(_FK, _FAST[id(params)], xi)
    except _MISS:
        _cache_fast(params)
    model = model_of(params)[1]
    out = np.empty((4, 4, 4))
    check(lib.ah_frames_md(model, _p(_vec(xi, 9, "xi")), _p(out.reshape(-1))), "frames")
    return out


def _rows(x, n: int, name: str) -> np.ndarray:
    a = np.ascontiguousarray(x, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(f"{name} must have shape (N, {n}), got {a.shape}")
    return a


def _batch_check(st: int, bad, what: str) -> None:
    if st < 0:
        check(st, f"{what}: row {int(bad[0])}")


def _batch3(params: Params | dict, fn: Any, what: str, xi, nu, third, third_name: str) -> np.ndarray:
    """One of the (xi, nu, X) -> (N, 8) batch loops of ah_dyn_batch.h."""
    model = model_of(params)[1]
    x, v, w = _rows(xi, 9, "xi"), _rows(nu, 8, "nu"), _rows(third, 8, third_name)
    if not x.shape[0] == v.shape[0] == w.shape[0]:
        raise ValueError(f"xi, nu, {third_name} need the same N, got {x.shape[0]}, {v.shape[0]}, {w.shape[0]}")
    out = np.empty((x.shape[0], 8))
    bad = ffi.new("long *")
    _batch_check(fn(model, x.shape[0], _p(x), _p(v), _p(w), _p(out), bad), bad, what)
    return out


def aba_batch(params: Params | dict, xi, nu, u_B) -> np.ndarray:
    """``aba`` over N states in one C loop: xi (N, 9), nu (N, 8), u_B (N, 8) -> nu_dot (N, 8)."""
    return _batch3(params, lib.ah_aba_batch, "aba_batch", xi, nu, u_B, "u_B")


def rnea_batch(params: Params | dict, xi, nu, nu_dot) -> np.ndarray:
    """``rnea`` over N states: xi (N, 9), nu (N, 8), nu_dot (N, 8) -> u_B (N, 8)."""
    return _batch3(params, lib.ah_rnea_batch, "rnea_batch", xi, nu, nu_dot, "nu_dot")


def mass_matrix_batch(params: Params | dict, xi) -> np.ndarray:
    """``mass_matrix`` over N configurations: xi (N, 9) -> M (N, 8, 8)."""
    model = model_of(params)[1]
    x = _rows(xi, 9, "xi")
    out = np.empty((x.shape[0], 8, 8))
    bad = ffi.new("long *")
    _batch_check(lib.ah_mass_matrix_batch(model, x.shape[0], _p(x), _p(out.reshape(-1)), bad), bad,
                 "mass_matrix_batch")
    return out


def xi_dot_from_nu(xi, nu) -> np.ndarray:
    """xi_dot = [v_W, 1/2 Xi(q) omega_B (eq 3.15), theta_dot], shape (9,)."""
    out = np.empty(9)
    check(lib.ah_xi_dot_from_nu(_p(_vec(xi, 9, "xi")), _p(_vec(nu, 8, "nu")), _p(out)), "xi_dot_from_nu")
    return out


def nu_dot_from_xi_ddot(xi, xi_dot, xi_ddot) -> np.ndarray:
    """nu_dot from xi, xi_dot, xi_ddot: a_W = r_ddot, theta_ddot and
    omega_dot_B = 2 (Xi(q)^T q_ddot - (q . q_dot) omega_B) / |q|^2 (= 2 Xi(q)^T q_ddot
    on |q| = 1), the time derivative of omega_B = 2 Xi(q)^T q_dot / |q|^2."""
    out = np.empty(8)
    check(lib.ah_nu_dot_from_xi_ddot(_p(_vec(xi, 9, "xi")), _p(_vec(xi_dot, 9, "xi_dot")),
                                     _p(_vec(xi_ddot, 9, "xi_ddot")), _p(out)), "nu_dot_from_xi_ddot")
    return out


def step(params: Params | dict, xi, nu, rotor_w, throttle, joint_cmd=(0.0, 0.0), dt: float = 1e-3, n: int = 1,
         config=None, **inputs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One or ``n`` plant steps from a given state (functional form of ``aerohook.sim.plant.Plant``):
    returns the new (xi, nu, rotor_w). ``config`` is a ``plant.PlantConfig``; ``inputs``
    are the optional ``battery_v``, ``f_ext_W``, ``tau_ext_W`` of ``Plant.step``."""
    from .sim.plant import Plant  # the plant wraps these dynamics; imported late to keep this module light

    prm = params if isinstance(params, Params) else Params.from_dict(params)
    plant = Plant(prm, config, xi=xi, nu=nu, rotor_w=rotor_w)
    plant.step(throttle, joint_cmd, dt=dt, n=n, **inputs)
    return plant.xi, plant.nu, plant.rotor_w
