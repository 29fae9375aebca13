"""Actuator models of the C core (shared_c/src/flight/ah_actuators.c), numpy float64 in/out.

Rotors: throttle [%] -> speed (eq 3.24, optional battery scaling) -> thrust and
drag torque about the base CoM (eqs 3.23-3.30), first-order lag (eq 7.2). Body
drag (eq 7.1). Dynamixel servos: current <-> torque with the deadband of eqs
4.4/4.5, joint friction, joint-limit spring-damper. ``params`` is an
``aerohook.params.Params`` (the default parameter file when omitted).
"""
from __future__ import annotations

import numpy as np

from .. import params as _params
from ..core.ffi import check, dptr, f64, lib

__all__ = [
    "rotor_speed_cmd", "throttle_for_speed", "rotor_wrench", "rotor_lag_rate", "rotor_lag_step",
    "drag_body_force", "servo_torque", "servo_current", "joint_friction", "joint_limit_torque",
]


def _c(prm: "_params.Params | None"):
    return (prm or _params.default()).to_c()


def _finite(a: np.ndarray, name: str) -> np.ndarray:
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or Inf")
    return a


def rotor_speed_cmd(throttle, battery_v: float = 0.0, params: "_params.Params | None" = None) -> np.ndarray:
    """Rotor speeds [rad/s] for throttles [%] in [0, 100]; battery_v > 0 scales k_r by V / V_nominal."""
    u = _finite(f64(throttle, (4,), "throttle"), "throttle")
    if np.any((u < 0) | (u > lib.AH_THROTTLE_MAX)):
        raise ValueError(f"throttle must lie in [0, {lib.AH_THROTTLE_MAX}] %, got {u}")
    w = np.zeros(4)
    check(lib.ah_rotor_speed_cmd(_c(params), dptr(u), float(battery_v), dptr(w)), "ah_rotor_speed_cmd")
    return w


def throttle_for_speed(w, battery_v: float = 0.0, params: "_params.Params | None" = None) -> np.ndarray:
    """Throttles [%] commanding rotor speeds w [rad/s] (not clamped)."""
    w = _finite(f64(w, (4,), "w"), "w")
    u = np.zeros(4)
    check(lib.ah_rotor_throttle_for_speed(_c(params), dptr(w), float(battery_v), dptr(u)), "ah_rotor_throttle_for_speed")
    return u


def rotor_wrench(w, params: "_params.Params | None" = None) -> tuple[np.ndarray, np.ndarray]:
    """(f_B, tau_B): total rotor force and torque about the base CoM in {B} for speeds w [rad/s]."""
    w = _finite(f64(w, (4,), "w"), "w")
    f, t = np.zeros(3), np.zeros(3)
    lib.ah_rotor_wrench(_c(params), dptr(w), dptr(f), dptr(t))
    return f, t


def rotor_lag_rate(w_cmd, w, params: "_params.Params | None" = None) -> np.ndarray:
    """w_dot = (w_cmd - w) / T (eq 7.2)."""
    wc, w = f64(w_cmd, (4,), "w_cmd"), f64(w, (4,), "w")
    out = np.zeros(4)
    lib.ah_rotor_lag_rate(_c(params), dptr(wc), dptr(w), dptr(out))
    return out


def rotor_lag_step(w_cmd, w, dt: float, params: "_params.Params | None" = None) -> np.ndarray:
    """Rotor speeds after dt [s] of the lag with a constant command (exact exponential step)."""
    wc, w = _finite(f64(w_cmd, (4,), "w_cmd"), "w_cmd"), f64(w, (4,), "w")
    check(lib.ah_rotor_lag_step(_c(params), dptr(wc), float(dt), dptr(w)), "ah_rotor_lag_step")
    return w


def drag_body_force(q, v_W, params: "_params.Params | None" = None) -> np.ndarray:
    """Linear drag -A v_W (eq 7.1) expressed in {B} for attitude q = [w, x, y, z]."""
    q, v = _finite(f64(q, (4,), "q"), "q"), _finite(f64(v_W, (3,), "v_W"), "v_W")
    n = np.linalg.norm(q)
    if n < 1e-9:
        raise ValueError("q must be a non-zero quaternion")
    q = q / n
    out = np.zeros(3)
    lib.ah_drag_body_force(_c(params), dptr(q), dptr(v), dptr(out))
    return out


def servo_torque(current: float, deadband: bool = True, params: "_params.Params | None" = None) -> float:
    """Servo torque [N m] for current [A]: eq 4.5 (deadband) or eq 3.39."""
    if not np.isfinite(current):
        raise ValueError("current must be finite")
    return float(lib.ah_servo_torque(_c(params), float(current), int(bool(deadband))))


def servo_current(tau: float, deadband: bool = True, params: "_params.Params | None" = None) -> float:
    """Current [A] giving torque tau [N m] through the same model (its inverse)."""
    if not np.isfinite(tau):
        raise ValueError("tau must be finite")
    return float(lib.ah_servo_current(_c(params), float(tau), int(bool(deadband))))


def joint_friction(theta_dot: float, v_eps: float = 1.0, params: "_params.Params | None" = None) -> float:
    """Friction torque -(b theta_dot + c tanh(theta_dot / v_eps)) [N m]."""
    return float(lib.ah_joint_friction(_c(params), float(theta_dot), float(v_eps)))


def joint_limit_torque(joint: int, theta: float, theta_dot: float, stiffness: float = 20.0,
                       damping: float = 0.02, params: "_params.Params | None" = None) -> float:
    """One-sided spring-damper torque [N m] of joint 0 or 1 outside its limits."""
    if joint not in (0, 1):
        raise ValueError(f"joint must be 0 or 1, got {joint}")
    return float(lib.ah_joint_limit_torque(_c(params), int(joint), float(theta), float(theta_dot),
                                           float(stiffness), float(damping)))
