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

import functools
import weakref
from typing import Any, Callable

import numpy as np

from .core.ffi import CoreError, ffi, lib
from .core.ffi import check as _core_check
from .params import Params

__all__ = ["aba", "lagrange", "rnea", "mass_matrix", "kinematics", "frames", "step", "xi_dot_from_nu",
           "nu_dot_from_xi_ddot", "model_of", "aba_batch", "rnea_batch", "mass_matrix_batch", "frames_batch",
           "DynamicsInputError"]

_MODELS: "weakref.WeakKeyDictionary[Params, tuple[Any, Any]]" = weakref.WeakKeyDictionary()


class DynamicsInputError(CoreError, ValueError):
    """The C core refused the input (NaN/Inf, a zero quaternion, a bad batch row): a
    ValueError, and the CoreError that the checked path has always raised."""


def _check(status: int, what: str) -> int:
    try:
        return _core_check(status, what)
    except CoreError as e:
        raise DynamicsInputError(str(e)) from None


# Fast path (aerohook._fastcall): the public functions below are C ``fastfn`` objects
# that find the model of a Params they have seen in a small identity-keyed registry
# and hand float64 arrays straight to the C core (no Python frame, no dict, no cffi
# cdata per call). Everything else (a dict or a new Params, lists, other dtypes or
# shapes, a C error status) goes to the checked Python function, which converts,
# registers the Params' model (built once, cached per Params) or raises.
try:
    from . import _fastcall
except ImportError:  # pragma: no cover - a build without the extension: the checked path serves
    _fastcall = None  # type: ignore[assignment]


def _addr(name: str) -> int:
    return int(ffi.cast("uintptr_t", ffi.addressof(lib, name)))


def _register(params: Any) -> None:
    """Make a Params' model known to the fast functions (a dict has no lasting identity)."""
    if _fastcall is not None and type(params) is Params and not _fastcall.registered(params):
        veh, model = model_of(params)
        _fastcall.register(params, int(ffi.cast("uintptr_t", model)), (veh, model))


def _fast(checked: Callable[..., Any], name: str, c_name: str, batch: bool, in_lens: tuple[int, ...],
          out_shape: tuple[int, ...]) -> Any:
    """The public function ``name``: a fastfn over C ``c_name`` falling back to ``checked``."""
    if _fastcall is None:  # pragma: no cover
        fn: Any = checked
    else:
        extra = (_MIN_ROWS[name],) if batch else ()
        fn = _fastcall.fastfn(checked, _addr(c_name), batch, in_lens, out_shape, *extra)
        functools.update_wrapper(fn, checked)
    fn.__name__ = fn.__qualname__ = name
    return fn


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
    _check(lib.ah_dyn_model_from_vehicle(veh, model), "ah_dyn_model_from_vehicle")
    return veh, model


def _model(params: Params | dict) -> Any:
    _register(params)
    return model_of(params)[1]


def _vec(x, n: int, name: str) -> np.ndarray:
    a = np.ascontiguousarray(x, dtype=np.float64)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
    return a


def _out(out: np.ndarray | None, shape: tuple[int, ...]) -> np.ndarray:
    """``out`` checked (float64, C-contiguous, writeable, exactly ``shape``) or a new array."""
    if out is None:
        return np.empty(shape)
    if not isinstance(out, np.ndarray) or out.dtype != np.float64:
        raise TypeError(f"out must be a float64 numpy array, got {type(out).__name__} "
                        f"{getattr(out, 'dtype', '')}".rstrip())
    if out.shape != shape or not out.flags.c_contiguous or not out.flags.writeable:
        raise ValueError(f"out must be a writeable C-contiguous array of shape {shape}, got {out.shape}")
    return out


def _p(a: np.ndarray):
    return ffi.from_buffer("double[]", a)


def _aba(params: Params | dict, xi, nu, u_B, *, out: np.ndarray | None = None) -> np.ndarray:
    """Forward dynamics (articulated-body algorithm): nu_dot, shape (8,). ``out``: a
    float64 (8,) array to fill and return instead of a new one."""
    model = _model(params)
    x, v, u = _vec(xi, 9, "xi"), _vec(nu, 8, "nu"), _vec(u_B, 8, "u_B")
    res = _out(out, (8,))
    _check(lib.ah_aba_md(model, _p(x), _p(v), _p(u), _p(res)), "aba")
    return res


def _rnea(params: Params | dict, xi, nu, nu_dot, *, out: np.ndarray | None = None) -> np.ndarray:
    """Inverse dynamics (recursive Newton-Euler): the u_B producing nu_dot, shape (8,)."""
    model = _model(params)
    x, v, a = _vec(xi, 9, "xi"), _vec(nu, 8, "nu"), _vec(nu_dot, 8, "nu_dot")
    res = _out(out, (8,))
    _check(lib.ah_rnea_md(model, _p(x), _p(v), _p(a), _p(res)), "rnea")
    return res


def _mass_matrix(params: Params | dict, xi, *, out: np.ndarray | None = None) -> np.ndarray:
    """Mass matrix in nu coordinates (8, 8): kinetic energy = 1/2 nu^T M nu; it maps
    nu_dot to the generalized force conjugate to nu, [R(q) f_t; tau_t; tau_J]."""
    model = _model(params)
    x = _vec(xi, 9, "xi")
    res = _out(out, (8, 8))
    _check(lib.ah_mass_matrix_md(model, _p(x), _p(res.reshape(-1))), "mass_matrix")
    return res


aba = _fast(_aba, "aba", "ah_aba_md", False, (9, 8, 8), (8,))
rnea = _fast(_rnea, "rnea", "ah_rnea_md", False, (9, 8, 8), (8,))
mass_matrix = _fast(_mass_matrix, "mass_matrix", "ah_mass_matrix_md", False, (9,), (8, 8))


def lagrange(params: Params | dict, xi, xi_dot, u_B) -> np.ndarray:
    """The thesis's Euler-Lagrange forward dynamics (SPEC section 6): xi_ddot, shape
    (9,). Forwards to ``aerohook.lagrange_model.lagrange`` (its options live there)."""
    from .lagrange_model import lagrange as _lagrange  # imported late: that module is optional here
    return _lagrange(params, xi, xi_dot, u_B)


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
    _check(lib.ah_kinematics(veh, _p(x), k), "kinematics")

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
    _check(lib.ah_system_jacobian_xi(veh, _p(x), _p(j_xi.reshape(-1))), "system_jacobian_xi")
    _check(lib.ah_system_jacobian_nu(veh, _p(x), _p(j_nu.reshape(-1))), "system_jacobian_nu")
    _check(lib.ah_hook_jacobian_nu(veh, _p(x), _p(j_hook.reshape(-1))), "hook_jacobian_nu")
    out.update(J_xi=j_xi, J_nu=j_nu, J_hook_nu=j_hook)
    return out


def _frames(params: Params | dict, xi, *, out: np.ndarray | None = None) -> np.ndarray:
    """Forward kinematics only: the frames {B}, {L1}, {L2} and the hook in {W}, shape
    (4, 4, 4) (``kinematics(...)["T_W"]`` without the CoMs and Jacobians; what
    Pinocchio's framesForwardKinematics puts in data.oMi / data.oMf). ``out``: a
    float64 (4, 4, 4) array to fill and return instead of a new one."""
    model = _model(params)
    x = _vec(xi, 9, "xi")
    res = _out(out, (4, 4, 4))
    _check(lib.ah_frames_md(model, _p(x), _p(res.reshape(-1))), "frames")
    return res


frames = _fast(_frames, "frames", "ah_frames_md", False, (9,), (4, 4, 4))


def _rows(x, n: int, name: str) -> np.ndarray:
    """A batch argument as it is: a float64 C-contiguous (N, n) array (large arrays are
    never copied behind the caller's back); sequences are converted once."""
    if isinstance(x, np.ndarray):
        if x.dtype != np.float64:
            raise TypeError(f"{name} must be a float64 array, got {x.dtype} (use {name}.astype(np.float64))")
        a = x
    else:
        try:
            a = np.array(x, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise TypeError(f"{name} must be an (N, {n}) float64 array: {e}") from None
    if a.ndim != 2 or a.shape[1] != n:
        raise ValueError(f"{name} must have shape (N, {n}), got {a.shape}")
    if not (a.flags.c_contiguous and a.flags.aligned):
        raise ValueError(f"{name} must be C-contiguous (use np.ascontiguousarray({name}))")
    return a


# Threads: a batch of N rows is cut into contiguous chunks, one per thread, each a call
# of the C batch's part entry on its rows (ah_*_batch_part: a chunk's output is stored
# as the whole batch's would be; aerohook._fastcall's pthread workers, the
# GIL released), so the result is the same bit for bit whatever ``threads`` is. A
# thread gets at least _MIN_ROWS rows, so a batch splits only from 2 x _MIN_ROWS rows:
# handing rows to a woken worker costs 10 to 20 us of wall time on the 2-core
# development machine, and two threads gained nothing below about 100 us of one-thread
# work (wall-clock pairs, 200 repeats each, split forced: aba x0.85 to x1.16 at N = 1024,
# x1.32 to x1.36 at 2048; rnea x0.89 to x1.52 at 2048, x1.21 to x1.74 at 3072; CRBA x0.96
# to x1.21 at 2048, x1.04 to x1.36 at 3072; frames x0.96 to x0.99 at 2048, x1.16 to
# x1.24 at 3072), so smaller batches stay on the calling thread. ``aerohook bench
# bindings`` prints the threaded figures.
_MIN_ROWS = {"aba_batch": 1024, "rnea_batch": 1536, "mass_matrix_batch": 1536, "frames_batch": 1536}


def _threads(threads: Any) -> int | None:
    """threads= checked: None (every usable core) or a positive int."""
    if threads is None:
        return None
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)):
        raise TypeError(f"threads must be a positive int or None, got {type(threads).__name__} {threads!r}")
    if threads < 1:
        raise ValueError(f"threads must be >= 1 (or None for every usable core), got {int(threads)}")
    return int(threads)


def _batch_run(name: str, fn: Any, model: Any, n: int, res: np.ndarray, ins: tuple[np.ndarray, ...],
               threads: int | None) -> None:
    """Rows of C batch ``fn`` on the worker threads (or in one cffi call without the extension)."""
    what = name
    if _fastcall is None:  # pragma: no cover - one thread through cffi
        bad = ffi.new("long *")
        st = fn(model, n, *(_p(a) for a in ins), _p(res.reshape(-1)), bad)
        bad_row = int(bad[0])
    else:
        def addr(a: np.ndarray) -> int:
            return int(a.ctypes.data)

        b, c = (addr(ins[1]), addr(ins[2])) if len(ins) == 3 else (0, 0)
        st, bad_row = _fastcall.rows(_addr(f"ah_{name}_part"), int(ffi.cast("uintptr_t", model)),
                                     len(ins), res.size // max(n, 1), _MIN_ROWS[name],
                                     None if threads is None else min(threads, _fastcall.MAX_THREADS), n, addr(res),
                                     addr(ins[0]), b, c)
    if st < 0:
        _check(st, f"{what}: row {bad_row}")


def _batch3(params: Params | dict, fn: Any, what: str, xi, nu, third, third_name: str,
            out: np.ndarray | None, threads: Any) -> np.ndarray:
    """One of the (xi, nu, X) -> (N, 8) batch loops of ah_dyn_batch.h, checked."""
    t = _threads(threads)
    x, v, w = _rows(xi, 9, "xi"), _rows(nu, 8, "nu"), _rows(third, 8, third_name)
    if not x.shape[0] == v.shape[0] == w.shape[0]:
        raise ValueError(f"xi, nu, {third_name} need the same N, got {x.shape[0]}, {v.shape[0]}, {w.shape[0]}")
    model = _model(params)
    res = _out(out, (x.shape[0], 8))
    _batch_run(what, fn, model, x.shape[0], res, (x, v, w), t)
    return res


def _batch_xi(params: Params | dict, fn: Any, what: str, xi, shape: tuple[int, ...],
              out: np.ndarray | None, threads: Any) -> np.ndarray:
    t = _threads(threads)
    x = _rows(xi, 9, "xi")
    model = _model(params)
    res = _out(out, (x.shape[0], *shape))
    _batch_run(what, fn, model, x.shape[0], res, (x,), t)
    return res


def _aba_batch(params: Params | dict, xi, nu, u_B, *, out: np.ndarray | None = None,
               threads: int | None = None) -> np.ndarray:
    """``aba`` over N states in one C call: xi (N, 9), nu (N, 8), u_B (N, 8) -> nu_dot (N, 8).
    Inputs are float64 C-contiguous arrays (TypeError / ValueError otherwise); a row the
    C core refuses (NaN, zero quaternion) raises DynamicsInputError naming the row.
    ``threads``: how many threads share the rows (default None: every core this process
    may use, os.sched_getaffinity); the result is the same bit for bit for any value, and
    a small batch stays on the calling thread."""
    return _batch3(params, lib.ah_aba_batch, "aba_batch", xi, nu, u_B, "u_B", out, threads)


def _rnea_batch(params: Params | dict, xi, nu, nu_dot, *, out: np.ndarray | None = None,
                threads: int | None = None) -> np.ndarray:
    """``rnea`` over N states: xi (N, 9), nu (N, 8), nu_dot (N, 8) -> u_B (N, 8); ``threads`` as ``aba_batch``."""
    return _batch3(params, lib.ah_rnea_batch, "rnea_batch", xi, nu, nu_dot, "nu_dot", out, threads)


def _mass_matrix_batch(params: Params | dict, xi, *, out: np.ndarray | None = None,
                       threads: int | None = None) -> np.ndarray:
    """``mass_matrix`` over N configurations: xi (N, 9) -> M (N, 8, 8); ``threads`` as ``aba_batch``."""
    return _batch_xi(params, lib.ah_mass_matrix_batch, "mass_matrix_batch", xi, (8, 8), out, threads)


def _frames_batch(params: Params | dict, xi, *, out: np.ndarray | None = None,
                  threads: int | None = None) -> np.ndarray:
    """``frames`` over N configurations: xi (N, 9) -> T_W (N, 4, 4, 4); ``threads`` as ``aba_batch``."""
    return _batch_xi(params, lib.ah_frames_batch, "frames_batch", xi, (4, 4, 4), out, threads)


aba_batch = _fast(_aba_batch, "aba_batch", "ah_aba_batch_part", True, (9, 8, 8), (8,))
rnea_batch = _fast(_rnea_batch, "rnea_batch", "ah_rnea_batch_part", True, (9, 8, 8), (8,))
mass_matrix_batch = _fast(_mass_matrix_batch, "mass_matrix_batch", "ah_mass_matrix_batch_part", True, (9,), (8, 8))
frames_batch = _fast(_frames_batch, "frames_batch", "ah_frames_batch_part", True, (9,), (4, 4, 4))


def xi_dot_from_nu(xi, nu) -> np.ndarray:
    """xi_dot = [v_W, 1/2 Xi(q) omega_B (eq 3.15), theta_dot], shape (9,)."""
    out = np.empty(9)
    _check(lib.ah_xi_dot_from_nu(_p(_vec(xi, 9, "xi")), _p(_vec(nu, 8, "nu")), _p(out)), "xi_dot_from_nu")
    return out


def nu_dot_from_xi_ddot(xi, xi_dot, xi_ddot) -> np.ndarray:
    """nu_dot from xi, xi_dot, xi_ddot: a_W = r_ddot, theta_ddot and
    omega_dot_B = 2 (Xi(q)^T q_ddot - (q . q_dot) omega_B) / |q|^2 (= 2 Xi(q)^T q_ddot
    on |q| = 1), the time derivative of omega_B = 2 Xi(q)^T q_dot / |q|^2."""
    out = np.empty(8)
    _check(lib.ah_nu_dot_from_xi_ddot(_p(_vec(xi, 9, "xi")), _p(_vec(xi_dot, 9, "xi_dot")),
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
