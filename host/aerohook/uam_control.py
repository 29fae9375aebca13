"""Manipulator-aware flight + arm controller of the C core (shared_c/src/flight/ah_uam_ctrl.c).

One ``step`` per control period: estimated state (xi, nu) and setpoints (base
position / yaw, joint targets) in; rotor throttles [%], Dynamixel goal currents [A]
and diagnostics (allocation flags, the inverse-dynamics feed-forward wrench) out.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .core.ffi import check, dptr, f64, ffi, lib
from .params import Params, default

__all__ = ["UamController", "UamCommand"]


@dataclass(frozen=True)
class UamCommand:
    throttles: np.ndarray       # (4,) [%]
    joint_currents: np.ndarray  # (2,) goal currents [A]
    wrench: np.ndarray          # (4,) [T, tau_B] requested from the allocation
    achieved: np.ndarray        # (4,) what the allocation delivers
    u_ff: np.ndarray            # (8,) inverse-dynamics u_B = [f_B, tau_B, tau_J] (zeros with ff off)
    nu_dot_cmd: np.ndarray      # (8,) [a_cmd_W, alpha_B, theta_ddot_cmd]
    q_des: np.ndarray           # (4,) attitude setpoint
    joint_ref: np.ndarray       # (2,) trajectory reference [rad]
    joint_ref_vel: np.ndarray   # (2,) [rad/s]
    joint_torque: np.ndarray    # (2,) [N m] before the current conversion
    yaw_reduced: bool
    thrust_shifted: bool
    roll_pitch_reduced: bool
    target_clamped: bool
    current_clamped: bool
    thrust_limited: bool        # collective thrust clamped to [thrust_min, thrust_max]


def _arr(cdata: Any, n: int) -> np.ndarray:
    return np.frombuffer(ffi.buffer(cdata, 8 * n), dtype=np.float64).copy()


class _FeedForwardBit:
    """A bool attribute that is one bit of the controller's ff mask (ah_uam_ctrl_t.ff)."""

    def __init__(self, bit: str):
        self.bit = bit

    def __get__(self, obj: "UamController | None", owner: type | None = None):
        if obj is None:
            return self
        return bool(obj.config.ff & getattr(lib, self.bit))

    def __set__(self, obj: "UamController", on: bool) -> None:
        mask = getattr(lib, self.bit)
        obj.config.ff = (obj.config.ff | mask) if on else (obj.config.ff & ~mask)


class UamController:
    """Position -> attitude -> rate control of the base with the inverse-dynamics
    feed-forward of the arm, and current-mode joint control.

    ``base_ff`` / ``joint_ff`` switch the two feed-forwards; ``config.base`` /
    ``config.arm`` are the C gain structs (cffi), tunable in place."""

    def __init__(self, params: Params | None = None, *, base_ff: bool = True, joint_ff: bool = True):
        self.params = params or default()
        self._vehicle = self.params.to_c()
        self.config = ffi.new("ah_uam_ctrl_t *")
        check(lib.ah_uam_init(self.config, self._vehicle), "ah_uam_init")
        self.base_ff, self.joint_ff = base_ff, joint_ff
        self._state = ffi.new("ah_uam_state_t *")
        self._sp = ffi.new("ah_uam_setpoint_t *")
        self._out = ffi.new("ah_uam_output_t *")
        lib.ah_uam_reset(self._state)

    base_ff = _FeedForwardBit("AH_UAM_FF_BASE")    # bool: inverse-dynamics feed-forward for the base
    joint_ff = _FeedForwardBit("AH_UAM_FF_JOINT")  # bool: ... for the joints

    def reset(self) -> None:
        lib.ah_uam_reset(self._state)

    @property
    def integrators(self) -> dict[str, np.ndarray]:
        s = self._state
        return {"rate": np.array(list(s.base.rate_int)), "velocity": np.array(list(s.base.vel_int)),
                "joint": np.array(list(s.arm.integ))}

    def step(self, xi, nu, dt: float, *, position=(0.0, 0.0, 0.0), yaw: float = 0.0, joint_targets=(0.0, 0.0),
             velocity=(0.0, 0.0, 0.0), acceleration=(0.0, 0.0, 0.0), battery_v: float = 0.0) -> UamCommand:
        """One control period of dt [s]. Raises (controller state unchanged) on NaN/Inf or bad sizes."""
        x, n = f64(xi, (9,), "xi"), f64(nu, (8,), "nu")
        p, v = f64(position, (3,), "position"), f64(velocity, (3,), "velocity")
        a = f64(acceleration, (3,), "acceleration")
        jt = f64(joint_targets, (2,), "joint_targets")
        sp = self._sp
        for i in range(3):
            sp.p[i], sp.v[i], sp.a[i] = p[i], v[i], a[i]
        sp.yaw = float(yaw)
        sp.joint_target[0], sp.joint_target[1] = jt[0], jt[1]
        check(lib.ah_uam_step(self.config, self._state, sp, dptr(x), dptr(n), float(dt), float(battery_v),
                              self._out), "ah_uam_step")
        o = self._out
        af, jf = o.alloc_flags, o.arm_flags
        return UamCommand(
            throttles=_arr(o.throttle, 4), joint_currents=_arr(o.joint_current, 2), wrench=_arr(o.wrench, 4),
            achieved=_arr(o.achieved, 4), u_ff=_arr(o.u_ff, 8), nu_dot_cmd=_arr(o.nu_dot_cmd, 8),
            q_des=_arr(o.q_des, 4), joint_ref=_arr(o.joint_ref, 2), joint_ref_vel=_arr(o.joint_ref_vel, 2),
            joint_torque=_arr(o.joint_torque, 2),
            yaw_reduced=bool(af & lib.AH_ALLOC_YAW_REDUCED), thrust_shifted=bool(af & lib.AH_ALLOC_THRUST_SHIFTED),
            roll_pitch_reduced=bool(af & lib.AH_ALLOC_RP_REDUCED),
            target_clamped=bool(jf & lib.AH_ARM_TARGET_CLAMPED), current_clamped=bool(jf & lib.AH_ARM_CURRENT_CLAMPED),
            thrust_limited=bool(o.thrust_limited))
