"""The simulated world around the plant: ground, landing gear, payload pallet, wind.

A thin wrapper over ``ah_world_*`` (shared_c/src/sim/ah_world.c, ah_contact.c): the
C core owns the whole step (contact forces evaluated at every RK4 stage, the
pallet's catch / carry / place state machine, the seeded turbulence filter), so
the same code can run under the firmware-side HIL plant. Geometry and contact
coefficients come from the ``[landing_gear]`` and ``[pallet]`` sections of
params.toml; wind is a property of the scenario (``Wind``).

Model choices (details in shared_c/include/aerohook/ah_world.h):

* feet and hook: spring-damper normal force, anchored stick-slip Coulomb friction;
* the resting pallet is an obstacle: its cuboid pushes the feet (``[pallet] body_*``)
  and the hook (its own ``hook_*`` law) out through the face of least penetration
  (the top for anything from above) with the same law; the pallet stays put;
* carried pallet, ``[pallet] attachment``: ``"pendulum"`` (default) its own point
  mass hanging from the hook on a tension-only rope, so it swings (thesis 2.2);
  or ``"rigid"``: a point mass at the hook (link 2's mass, first moment and
  parallel-axis inertia grow), the quasi-static limit of that pendulum;
* catch: hook point inside the loop's opening moving upward faster than
  ``catch_speed``; place: rigid, the ground carries the pallet's whole weight;
  pendulum, rope slack, pallet on the ground and the hook out of the loop;
* wind: mean + 1-cosine gust + first-order Dryden-like turbulence, applied as the
  linear drag of eq 7.1 on the air-relative velocity.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import params as _params
from .. import rotation
from ..core.ffi import check, f64, ffi, lib
from .plant import PlantConfig

__all__ = ["Wind", "Truth", "World", "PALLET_CONTACT_HOOK"]

PALLET_CONTACT_HOOK = lib.AH_WORLD_PALLET_CONTACT_HOOK  # Truth.pallet_contact bit of the hook


class _Part:
    """A copy of a slice of an array field: ``position = _Part("xi", 0, 3)``."""

    def __init__(self, field: str, lo: int, hi: int):
        self.field, self.lo, self.hi = field, lo, hi

    def __get__(self, obj: Any, owner: type | None = None) -> Any:
        if obj is None:
            return self
        return getattr(obj, self.field)[self.lo:self.hi].copy()


@dataclass
class Wind:
    """Wind in {W} [m/s]: mean + 1-cosine gust + seeded turbulence (all zero: calm air)."""

    mean_W: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gust_amp_W: tuple[float, float, float] = (0.0, 0.0, 0.0)  # peak of the 1-cosine gust
    gust_start: float = 0.0                                    # [s]
    gust_duration: float = 0.0                                 # [s], 0: no gust
    turb_sigma: tuple[float, float, float] = (0.0, 0.0, 0.0)   # std per axis [m/s]
    turb_length: tuple[float, float, float] = (5.0, 5.0, 2.0)  # scale lengths [m], E (low altitude)
    turb_airspeed_min: float = 1.0                             # floor on V in a = exp(-V dt / L) [m/s]


@dataclass
class Truth:
    """The physical truth after a step (numpy float64 arrays; layouts of docs/conventions.md)."""

    t: float
    xi: np.ndarray
    nu: np.ndarray
    rotor_w: np.ndarray
    nu_dot: np.ndarray
    specific_force_B: np.ndarray   # IMU at the base CoM: R^T (a_W - g_W)
    omega_B: np.ndarray
    hook_W: np.ndarray
    hook_vel_W: np.ndarray
    foot_force_W: np.ndarray       # 4 x 3, ground on each foot
    hook_force_W: np.ndarray       # ground on the hook
    pallet_force_W: np.ndarray     # ground on the carried pallet
    wind_force_W: np.ndarray
    foot_contact: np.ndarray       # 4 bools
    hook_contact: bool
    pallet_carried: bool
    pallet_event: str              # "none", "caught" or "released" during the last step(s)
    pallet_pos_W: np.ndarray       # bottom centre
    pallet_vel_W: np.ndarray
    pallet_yaw: float
    wind_W: np.ndarray
    rope_force_W: np.ndarray       # pendulum attachment: the rope's pull on the pallet
    rope_taut: bool
    pallet_contact: int            # resting pallet's body touched: bit i foot i, bit 4 (PALLET_CONTACT_HOOK) the hook
    pallet_body_force_W: np.ndarray  # sum of the resting pallet's body forces on the vehicle (feet + hook)

    @property
    def pallet_foot_contact(self) -> np.ndarray:
        """4 bools: foot i touches the resting pallet's body."""
        return np.array([bool(self.pallet_contact >> i & 1) for i in range(4)])

    @property
    def pallet_hook_contact(self) -> bool:
        """The hook touches the resting pallet's body (not its loop)."""
        return bool(self.pallet_contact & PALLET_CONTACT_HOOK)

    def __getattr__(self, name: str) -> Any:
        # A truth made by World.step holds one copy of the C struct (``_raw``) and makes each
        # array field, a view into it, on first use: a lockstep step reads only a few of them.
        raw = self.__dict__.get("_raw")
        where = _TRUTH_SLICES.get(name) if raw is not None else None
        if where is None:
            if name == "foot_contact" and raw is not None:
                v = self.__dict__["foot_contact"] = np.array(_I4.unpack_from(raw.base, _FOOT_OFF), dtype=bool)
                return v
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        i0, n, shape = where
        v = raw[i0:i0 + n] if shape is None else raw[i0:i0 + n].reshape(shape)
        self.__dict__[name] = v
        return v

    position = _Part("xi", 0, 3)      # r_W
    quaternion = _Part("xi", 3, 7)    # q (w, x, y, z)
    joints = _Part("xi", 7, 9)        # theta
    joint_rates = _Part("nu", 6, 8)   # theta_dot

    @property
    def contact_force_W(self) -> np.ndarray:
        """Sum of every ground force on the vehicle and the pallet it carries (feet, hook, pallet)."""
        return self.foot_force_W.sum(axis=0) + self.hook_force_W + self.pallet_force_W


_EVENTS = {lib.AH_PALLET_NONE: "none", lib.AH_PALLET_CAUGHT: "caught", lib.AH_PALLET_RELEASED: "released"}


def _arr(cdata, n: int) -> np.ndarray:
    return np.frombuffer(ffi.buffer(cdata, 8 * n), dtype=np.float64).copy()


# (field, shape) of the double arrays of ah_world_truth_t, read in one copy of the struct
_TRUTH_ARRAYS = (("xi", (9,)), ("nu", (8,)), ("rotor_w", (4,)), ("nu_dot", (8,)), ("specific_force_B", (3,)),
                 ("omega_B", (3,)), ("hook_W", (3,)), ("hook_vel_W", (3,)), ("foot_force_W", (4, 3)),
                 ("hook_force_W", (3,)), ("pallet_force_W", (3,)), ("wind_force_W", (3,)),
                 ("pallet_pos_W", (3,)), ("pallet_vel_W", (3,)), ("wind_W", (3,)), ("rope_force_W", (3,)),
                 ("pallet_body_force_W", (3,)))
_TRUTH_LAYOUT = tuple((name, shape, ffi.offsetof("ah_world_truth_t", name) // 8, int(np.prod(shape)))
                      for name, shape in _TRUTH_ARRAYS)


_TRUTH_NDOUBLE = ffi.sizeof("ah_world_truth_t") // 8
# the int fields, read from the same copy of the struct as the arrays (one C->Python crossing per truth)
_FOOT_OFF = ffi.offsetof("ah_world_truth_t", "foot_contact")
_INT_FIELDS = ("hook_contact", "pallet_carried", "pallet_event", "rope_taut", "pallet_contact")
_INT_OFFS = tuple(ffi.offsetof("ah_world_truth_t", n) for n in _INT_FIELDS)
_T_OFF, _YAW_OFF = ffi.offsetof("ah_world_truth_t", "t"), ffi.offsetof("ah_world_truth_t", "pallet_yaw")
_I4 = struct.Struct("=4i")
_I1 = struct.Struct("=i")
_D1 = struct.Struct("=d")


_TRUTH_SLICES = {name: (i0, n, None if len(shape) == 1 else shape) for name, shape, i0, n in _TRUTH_LAYOUT}


def _truth(tr: Any) -> Truth:
    buf = bytearray(ffi.buffer(tr))  # one copy; the arrays are (writable) views of it, made on first use
    raw = np.frombuffer(buf, dtype=np.float64, count=_TRUTH_NDOUBLE)
    truth = Truth.__new__(Truth)
    d = truth.__dict__
    d["_raw"] = raw
    d["t"] = _D1.unpack_from(buf, _T_OFF)[0]
    d["pallet_yaw"] = _D1.unpack_from(buf, _YAW_OFF)[0]
    hook, carried, event, taut, pallet_contact = [_I1.unpack_from(buf, o)[0] for o in _INT_OFFS]
    d["hook_contact"], d["pallet_carried"], d["rope_taut"] = bool(hook), bool(carried), bool(taut)
    d["pallet_contact"] = int(pallet_contact)
    d["pallet_event"] = _EVENTS[event]
    return truth


def _contact(src: dict[str, Any], prefix: str = "") -> dict[str, float]:
    keys = ("stiffness", "damping", "mu", "tangent_stiffness", "tangent_damping")
    try:
        return {k: float(src[prefix + k]) for k in keys}
    except KeyError as exc:
        raise ValueError(f"contact parameters lack '{exc.args[0]}'") from exc


def world_params(params: "_params.Params", wind: Wind, pallet: bool = True, ground_z: float = 0.0,
                 pallet_attachment: str | None = None) -> Any:
    """A freshly allocated ``ah_world_params_t *`` from the parameter set and the wind."""
    d = params.to_dict()
    if "landing_gear" not in d:
        raise ValueError("the parameter set has no [landing_gear] section (see data/params.toml)")
    lg = d["landing_gear"]
    wp = ffi.new("ah_world_params_t *")
    wp.ground_z = float(ground_z)
    feet = f64(lg["feet"], (4, 3), "landing_gear.feet")
    for i, v in enumerate(feet.ravel()):
        wp.feet_B[i] = v
    for name, src in (("gear", _contact(lg)), ("hook", _contact(lg, "hook_"))):
        for k, v in src.items():
            setattr(getattr(wp, name), k, v)
    if pallet:
        if "pallet" not in d:
            raise ValueError("the parameter set has no [pallet] section (see data/params.toml)")
        pl = d["pallet"]
        wp.pallet_enabled = 1
        wp.pallet_mass = float(pl["mass"])
        size = f64(pl["size"], (3,), "pallet.size")
        for i in range(3):
            wp.pallet_size[i] = size[i]
        for k in ("loop_width", "loop_height", "loop_depth", "catch_speed"):
            setattr(wp, k, float(pl[k]))
        for k, v in _contact(pl).items():
            setattr(wp.pallet_ground, k, v)
        for k, v in _contact(pl, "body_").items():
            setattr(wp.pallet_body, k, v)
        mode = pallet_attachment or pl.get("attachment", "rigid")
        if mode not in ("rigid", "pendulum"):
            raise ValueError(f"pallet attachment must be 'rigid' or 'pendulum', got {mode!r}")
        wp.pallet_pendulum = int(mode == "pendulum")
        if wp.pallet_pendulum:
            wp.rope_stiffness, wp.rope_damping = float(pl["rope_stiffness"]), float(pl["rope_damping"])
    for name in ("mean_W", "gust_amp_W", "turb_sigma", "turb_length"):
        v = f64(getattr(wind, name), (3,), f"wind.{name}")
        for i in range(3):
            getattr(wp, "wind_" + name if name == "mean_W" else name)[i] = v[i]
    wp.gust_start, wp.gust_duration = float(wind.gust_start), float(wind.gust_duration)
    wp.turb_airspeed_min = float(wind.turb_airspeed_min)
    st = lib.ah_world_params_check(wp)
    if st < 0:
        raise ValueError(f"bad world parameters (ah_world_params_check status {st}): NaN, negative "
                         "coefficient, zero size or turbulence length")
    return wp


_ZERO3 = (0.0, 0.0, 0.0)
_THROTTLE_MAX = lib.AH_THROTTLE_MAX


def _numbers(x: Any, n: int, name: str) -> list[float] | tuple[float, ...]:
    """x as n finite floats (a flat sequence or 1-D array), or a ValueError naming the input."""
    if x is _ZERO3:
        return x
    if isinstance(x, np.ndarray):
        if x.ndim != 1:
            raise ValueError(f"{name} must hold {n} numbers, got shape {x.shape}")
        x = x.tolist()
    try:
        a = [float(v) for v in x]
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must hold {n} numbers: {exc}") from exc
    if len(a) != n:
        raise ValueError(f"{name} must hold {n} numbers, got shape {np.shape(x)}")
    for v in a:
        if not math.isfinite(v):
            raise ValueError(f"{name} contains NaN or Inf")
    return a


# the input struct as packed doubles (layout asserted at import: a reordering in ah_plant.h fails loudly)
_INPUT = struct.Struct("=16d")
if not (ffi.sizeof("ah_plant_input_t") == _INPUT.size and ffi.offsetof("ah_plant_input_t", "battery_v") == 48
        and ffi.offsetof("ah_plant_input_t", "f_ext_W") == 56 and ffi.offsetof("ah_plant_input_t", "f_hook_W") == 104):
    raise ImportError("ah_plant_input_t no longer has the layout world.py packs (see ah_plant.h)")


class World:
    """Plant + ground + pallet + wind; deterministic for a given seed.

    ``step(dt, throttle, joint_cmd)`` advances the world and returns a ``Truth``.
    Bad input (NaN, throttle outside [0, 100] %, dt <= 0) raises ``ValueError`` and
    leaves the world unchanged.
    """

    def __init__(self, params: "_params.Params | None" = None, config: PlantConfig | None = None,
                 wind: Wind | None = None, seed: int = 0, pallet: bool = True, ground_z: float = 0.0,
                 pallet_pos=(1.0, 0.0, 0.0), pallet_yaw: float = 0.0, pallet_attachment: str | None = None):
        self.params = params or _params.default()
        self.config = config or PlantConfig()
        self.wind = wind or Wind()
        if not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2 ** 64:
            raise ValueError(f"seed must be an integer in [0, 2^64), got {seed!r}")
        self.seed = int(seed)
        self._p = self.params.to_c()
        self._wp = world_params(self.params, self.wind, pallet, ground_z, pallet_attachment)
        self._w = ffi.new("ah_world_t *")
        check(lib.ah_world_init(self._w, self._p, self.config.to_c(), self._wp, self.seed), "ah_world_init")
        self._in = ffi.new("ah_plant_input_t *")
        self._in_buf = ffi.buffer(self._in)
        self._tr = ffi.new("ah_world_truth_t *")
        # by default the pallet waits 1 m ahead of the origin, clear of a vehicle standing there
        self.set_pallet(pallet_pos, pallet_yaw)

    # ---- geometry --------------------------------------------------------------------
    @property
    def feet_B(self) -> np.ndarray:
        return _arr(self._w.wp.feet_B, 12).reshape(4, 3)

    @property
    def ground_z(self) -> float:
        return float(self._w.wp.ground_z)

    @property
    def pallet_mass(self) -> float:
        return float(self._w.wp.pallet_mass) if self._w.wp.pallet_enabled else 0.0

    # ---- state -----------------------------------------------------------------------
    def set_state(self, xi, nu=None, rotor_w: float | np.ndarray = 0.0, t: float | None = None) -> None:
        xi = f64(xi, (9,), "xi")
        nu = np.zeros(8) if nu is None else f64(nu, (8,), "nu")
        w = np.broadcast_to(np.asarray(rotor_w, dtype=np.float64), (4,)).copy()
        s = ffi.new("ah_plant_state_t *")
        for i in range(9):
            s.xi[i] = xi[i]
        for i in range(8):
            s.nu[i] = nu[i]
        for i in range(4):
            s.rotor_w[i] = w[i]
        s.t = self.t if t is None else float(t)
        st = lib.ah_world_set_state(self._w, s)
        if st < 0:
            raise ValueError(f"bad state (status {st}): NaN/Inf or a zero quaternion")

    def place_on_ground(self, x: float = 0.0, y: float = 0.0, theta=(0.0, 0.0), t: float = 0.0) -> None:
        """Level, at rest, the lowest of the feet and the hook just touching the ground
        (the contact springs then take up the weight)."""
        th = f64(theta, (2,), "theta")
        self.set_state([x, y, 0.0, 1.0, 0.0, 0.0, 0.0, th[0], th[1]], np.zeros(8), 0.0, t)
        lowest = min(float(np.min(self.feet_B[:, 2])), float(self.truth().hook_W[2]))
        self.set_state([x, y, self.ground_z - lowest, 1.0, 0.0, 0.0, 0.0, th[0], th[1]], np.zeros(8), 0.0, t)

    def set_pallet(self, pos_W, yaw: float = 0.0) -> None:
        """Put the pallet down at rest: bottom centre at pos_W (z snaps to the ground)."""
        p = f64(pos_W, (3,), "pallet pos_W")
        st = lib.ah_world_set_pallet(self._w, ffi.cast("double *", ffi.from_buffer(p)), float(yaw))
        if st < 0:
            raise ValueError(f"bad pallet pose (status {st}): pos_W and yaw must be finite")

    @property
    def t(self) -> float:
        return float(self._w.plant.t)

    @property
    def xi(self) -> np.ndarray:
        return _arr(self._w.plant.xi, 9)

    @property
    def nu(self) -> np.ndarray:
        return _arr(self._w.plant.nu, 8)

    @property
    def rotor_w(self) -> np.ndarray:
        return _arr(self._w.plant.rotor_w, 4)

    @property
    def pallet_carried(self) -> bool:
        return bool(self._w.pallet.carried)

    @property
    def n_catches(self) -> int:
        return int(self._w.n_catches)

    @property
    def n_releases(self) -> int:
        return int(self._w.n_releases)

    def contact_energy(self) -> float:
        """Elastic energy in the feet and hook contact springs (ground and resting pallet) [J]."""
        tr = self.truth()
        R = rotation.to_matrix(tr.xi[3:7])
        e = 0.0
        for i, fb in enumerate(self.feet_B):
            p = tr.xi[0:3] + R @ fb
            e += lib.ah_contact_energy(ffi.addressof(self._w[0], "wp", "gear"), ffi.addressof(self._w[0], "feet", i),
                                       self.ground_z, list(p))
        e += lib.ah_contact_energy(ffi.addressof(self._w[0], "wp", "hook"), ffi.addressof(self._w[0], "hook"),
                                   self.ground_z, list(tr.hook_W))
        if self._w.wp.pallet_enabled and not self._w.pallet.carried:
            box = ffi.addressof(self._w[0], "pallet_box")
            for i, fb in enumerate(self.feet_B):
                foot = tr.xi[0:3] + R @ fb
                e += lib.ah_contact_box_energy(ffi.addressof(self._w[0], "wp", "pallet_body"),
                                               ffi.addressof(self._w[0], "pallet_feet", i), box, list(foot))
            e += lib.ah_contact_box_energy(ffi.addressof(self._w[0], "wp", "hook"),
                                           ffi.addressof(self._w[0], "pallet_hook"), box, list(tr.hook_W))
        return float(e)

    # ---- stepping --------------------------------------------------------------------
    def _set_input(self, throttle, joint_cmd, battery_v, f_ext_W, tau_ext_W) -> None:
        u = _numbers(throttle, 4, "throttle")
        jc = _numbers(joint_cmd, 2, "joint_cmd")
        fe = _numbers(f_ext_W, 3, "f_ext_W")
        te = _numbers(tau_ext_W, 3, "tau_ext_W")
        tmax = _THROTTLE_MAX
        for v in u:
            if v < 0.0 or v > tmax:
                raise ValueError(f"throttle must lie in [0, {tmax}] %, got {u}")
        if not math.isfinite(battery_v) or (self.config.battery_scaling and not battery_v > 0):
            raise ValueError(f"battery_v must be finite (and > 0 with battery scaling), got {battery_v}")
        # ah_plant_input_t is 16 doubles in a row: throttle, joint_cmd, battery_v, f_ext_W, tau_ext_W, f_hook_W
        _INPUT.pack_into(self._in_buf, 0, *u, *jc, float(battery_v), *fe, *te, 0.0, 0.0, 0.0)

    def step(self, dt: float, throttle, joint_cmd=(0.0, 0.0), n: int = 1, battery_v: float = 0.0,
             f_ext_W=_ZERO3, tau_ext_W=_ZERO3) -> Truth:
        """Advance n steps of dt [s] with the inputs held; the truth after the last one."""
        if not (isinstance(dt, (int, float, np.floating)) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive finite number, got {dt!r}")
        if int(n) < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        self._set_input(throttle, joint_cmd, battery_v, f_ext_W, tau_ext_W)
        if n == 1:  # a failed C step leaves the world unchanged by itself
            check(lib.ah_world_step(self._w, self._in, float(dt), self._tr), "ah_world_step")
            self._tr.pallet_event = self._w.last_event
            return _truth(self._tr)
        backup = ffi.new("ah_world_t *", self._w[0])
        st = lib.ah_world_run(self._w, self._in, float(dt), int(n), self._tr)
        if st < 0:
            self._w[0] = backup[0]
            check(st, "ah_world_run")
        return _truth(self._tr)

    def truth(self, throttle=(0.0, 0.0, 0.0, 0.0), joint_cmd=(0.0, 0.0)) -> Truth:
        """The truth at the current state for these inputs (no time passes)."""
        self._set_input(throttle, joint_cmd, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        tr = ffi.new("ah_world_truth_t *")
        check(lib.ah_world_truth(self._w, self._in, tr), "ah_world_truth")
        return _truth(tr)

    def __repr__(self) -> str:
        return f"World(t={self.t:.4f}, seed={self.seed}, r_W={np.round(self.xi[:3], 4)}, carried={self.pallet_carried})"


