"""The simulated UAM plant: a thin wrapper over ``ah_plant_step`` (shared_c/src/sim/ah_plant.c).

State: ``xi`` (9: r_W, q_wxyz, theta), ``nu`` (8: v_W, omega_B, theta_dot), rotor
speeds ``rotor_w`` (4) and time ``t``. Inputs held over a step: throttles [%],
joint commands (torque [N m] or Dynamixel current [A]), battery voltage and an
optional external world-frame force / torque on the base. Integrators: ``"rk4"``
(classical RK4, quaternion renormalized after the step) and ``"semi_implicit"``
(symplectic Euler with the exact quaternion step of eq 3.16).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from .. import params as _params
from ..core.ffi import check, f64, ffi, lib

__all__ = ["PlantConfig", "Plant"]

_INTEGRATORS = {"rk4": lib.AH_PLANT_RK4, "semi_implicit": lib.AH_PLANT_SEMI_IMPLICIT}
_JOINT_INPUTS = {"torque": lib.AH_JOINT_TORQUE, "current": lib.AH_JOINT_CURRENT}


def _c_defaults() -> Any:
    c = ffi.new("ah_plant_config_t *")
    lib.ah_plant_config_default(c)
    return c


_D = _c_defaults()


@dataclass
class PlantConfig:
    """Which effects the plant models; the defaults are the C core's (ah_plant_config_default)."""

    integrator: str = "rk4"
    joint_input: str = "torque"
    servo_deadband: bool = bool(_D.servo_deadband)
    rotor_lag: bool = bool(_D.rotor_lag)
    battery_scaling: bool = bool(_D.battery_scaling)
    rotor_forces: bool = bool(_D.rotor_forces)
    drag: bool = bool(_D.drag)
    joint_friction: bool = bool(_D.joint_friction)
    joint_limits: bool = bool(_D.joint_limits)
    friction_v_eps: float = float(_D.friction_v_eps)
    limit_stiffness: float = float(_D.limit_stiffness)
    limit_damping: float = float(_D.limit_damping)

    @classmethod
    def rigid(cls, **kw: Any) -> "PlantConfig":
        """Rigid-body physics only: no rotor lag, drag, friction or limits (for conservation checks)."""
        base = dict(rotor_lag=False, drag=False, joint_friction=False, joint_limits=False)
        base.update(kw)
        return cls(**base)

    def to_c(self) -> Any:
        if self.integrator not in _INTEGRATORS:
            raise ValueError(f"integrator must be one of {sorted(_INTEGRATORS)}, got {self.integrator!r}")
        if self.joint_input not in _JOINT_INPUTS:
            raise ValueError(f"joint_input must be one of {sorted(_JOINT_INPUTS)}, got {self.joint_input!r}")
        c = ffi.new("ah_plant_config_t *")
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "integrator":
                v = _INTEGRATORS[v]
            elif f.name == "joint_input":
                v = _JOINT_INPUTS[v]
            setattr(c, f.name, int(v) if isinstance(v, bool) else v)
        return c


class Plant:
    """One simulated vehicle. ``step(...)`` advances it; the state arrays are returned as copies."""

    def __init__(self, params: "_params.Params | None" = None, config: PlantConfig | None = None,
                 xi=None, nu=None, rotor_w: float | np.ndarray | None = None):
        self.params = params or _params.default()
        self.config = config or PlantConfig()
        self._p = self.params.to_c()
        self._m = ffi.new("ah_dyn_model_t *")
        check(lib.ah_dyn_model_from_vehicle(self._p, self._m), "ah_dyn_model_from_vehicle")
        self._cfg = self.config.to_c()
        self._s = ffi.new("ah_plant_state_t *")
        self._in = ffi.new("ah_plant_input_t *")
        lib.ah_plant_state_init(self._s, [0.0, 0.0, 0.0], [0.0, 0.0], 0.0)
        xi0 = np.frombuffer(ffi.buffer(self._s.xi), dtype=np.float64).copy() if xi is None else xi
        nu0 = np.zeros(8) if nu is None else nu
        w0 = np.zeros(4) if rotor_w is None else rotor_w
        self.set_state(xi0, nu0, w0, 0.0)

    # ---- state ---------------------------------------------------------------------
    def set_state(self, xi, nu, rotor_w, t: float | None = None) -> None:
        xi = f64(xi, (9,), "xi")
        nu = f64(nu, (8,), "nu")
        w = np.broadcast_to(np.asarray(rotor_w, dtype=np.float64), (4,)).copy()
        for a, name in ((xi, "xi"), (nu, "nu"), (w, "rotor_w")):
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name} contains NaN or Inf")
        n = np.linalg.norm(xi[3:7])
        if n < 1e-9:
            raise ValueError("xi's quaternion must be non-zero")
        xi[3:7] /= n
        ffi.memmove(self._s.xi, ffi.from_buffer(xi), 9 * 8)
        ffi.memmove(self._s.nu, ffi.from_buffer(nu), 8 * 8)
        ffi.memmove(self._s.rotor_w, ffi.from_buffer(w), 4 * 8)
        if t is not None:
            self._s.t = float(t)

    @property
    def t(self) -> float:
        return float(self._s.t)

    @property
    def xi(self) -> np.ndarray:
        return np.frombuffer(ffi.buffer(self._s.xi), dtype=np.float64).copy()

    @property
    def nu(self) -> np.ndarray:
        return np.frombuffer(ffi.buffer(self._s.nu), dtype=np.float64).copy()

    @property
    def rotor_w(self) -> np.ndarray:
        return np.frombuffer(ffi.buffer(self._s.rotor_w), dtype=np.float64).copy()

    # ---- inputs --------------------------------------------------------------------
    def _set_input(self, throttle, joint_cmd, battery_v, f_ext_W, tau_ext_W) -> None:
        u = f64(throttle, (4,), "throttle")
        jc = f64(joint_cmd, (2,), "joint_cmd")
        fe, te = f64(f_ext_W, (3,), "f_ext_W"), f64(tau_ext_W, (3,), "tau_ext_W")
        for a, name in ((u, "throttle"), (jc, "joint_cmd"), (fe, "f_ext_W"), (te, "tau_ext_W")):
            if not np.all(np.isfinite(a)):
                raise ValueError(f"{name} contains NaN or Inf")
        if np.any((u < 0) | (u > lib.AH_THROTTLE_MAX)):
            raise ValueError(f"throttle must lie in [0, {lib.AH_THROTTLE_MAX}] %, got {u}")
        if not np.isfinite(battery_v) or (self.config.battery_scaling and not battery_v > 0):
            raise ValueError(f"battery_v must be finite (and > 0 with battery scaling), got {battery_v}")
        for i in range(4):
            self._in.throttle[i] = u[i]
        for i in range(2):
            self._in.joint_cmd[i] = jc[i]
        for i in range(3):
            self._in.f_ext_W[i] = fe[i]
            self._in.tau_ext_W[i] = te[i]
        self._in.battery_v = float(battery_v)

    def step(self, throttle, joint_cmd=(0.0, 0.0), dt: float = 1e-3, n: int = 1, battery_v: float = 0.0,
             f_ext_W=(0.0, 0.0, 0.0), tau_ext_W=(0.0, 0.0, 0.0)) -> None:
        """Advance n steps of dt [s] with these inputs held. Raises (state unchanged) on bad input."""
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive finite number, got {dt}")
        if int(n) < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        self._set_input(throttle, joint_cmd, battery_v, f_ext_W, tau_ext_W)
        if n == 1:
            check(lib.ah_plant_step(self._p, self._m, self._cfg, self._in, float(dt), self._s), "ah_plant_step")
        else:
            backup = ffi.new("ah_plant_state_t *", self._s[0])
            st = lib.ah_plant_run(self._p, self._m, self._cfg, self._in, float(dt), int(n), self._s)
            if st < 0:
                self._s[0] = backup[0]
            check(st, "ah_plant_run")

    def evaluate(self, throttle, joint_cmd=(0.0, 0.0), battery_v: float = 0.0,
                 f_ext_W=(0.0, 0.0, 0.0), tau_ext_W=(0.0, 0.0, 0.0)) -> dict[str, np.ndarray]:
        """The right-hand side at the current state: u_B, nu_dot, rotor rates, joint torque parts."""
        self._set_input(throttle, joint_cmd, battery_v, f_ext_W, tau_ext_W)
        ev = ffi.new("ah_plant_eval_t *")
        check(lib.ah_plant_eval(self._p, self._m, self._cfg, self._in, self._s, ev), "ah_plant_eval")
        return {k: np.array(list(getattr(ev, k)), dtype=np.float64) for k in
                ("u_B", "nu_dot", "rotor_w_dot", "rotor_w_cmd", "tau_motor", "tau_friction", "tau_limit")}

    def __repr__(self) -> str:
        return f"Plant(t={self.t:.4f}, xi={np.round(self.xi, 4)}, config={asdict(self.config)})"
