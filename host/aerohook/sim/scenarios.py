"""The thesis's dynamics experiments (chapter 6) on the aerohook plant.

Each runner flies the plant (``aerohook.sim.plant.Plant``, RK4 at 1 kHz, default
effects: rotor lag, drag, joint friction and limits) from rest at 0.5 m with the
rotors at *hover thrust*, and returns the time histories plus the numbers the
thesis states as outcomes:

6.1  theta_2(0) = -pi/2, no joint torques: link 2 swings down, the base drifts +x
     (the case the thesis's Newton-Euler model got wrong: nothing moved).
6.2  0.1 N m on joint 1 from the hanging pose: the base yaws opposite to link 1 and
     keeps its position; the joint speed peaks, then settles.
6.3  theta_2(0) = +pi/2, no joint torques: the base drifts -x, tilts, then loses
     altitude.
6.4  0.05 N m on joint 2 from the hanging pose: link 2 rises, the base pitches the
     other way, drifts -x and accelerates down.

Hover thrust: the thesis sets equal rotor thrusts that cancel the weight, on a
rotor layout symmetric about the base CoM. Our rotors sit asymmetrically about
the CoM (SPEC 4), where equal thrusts would pitch the base at ~3 rad/s^2 by
themselves; "hover" here is the rotor speeds whose total thrust equals the
total weight with zero torque about the base CoM (the thesis's intent), fixed
for the run. 6.3 and 6.4 scale the arm's masses and inertias up (the thesis
does, to make the effects visible; it gives no factor, ARM_SCALE is ours).

The thesis simulated the rigid bodies alone; these runs keep the default joint
friction and stops (pass ``config=PlantConfig.rigid()`` for the bare model). With
them, 6.2's "joint speed peaks, then settles" is the friction balance
(tau - c) / b = 8 rad/s followed by the joint-1 stop; without friction the joint
spins up without bound (link inertia about joint 1 ~2.6e-5 kg m^2). In 6.1 the
viscous term (0.01 N m s/rad on link 2's ~3.7e-4 kg m^2) makes link 2 creep down
rather than swing; at the 6.3 arm scale it swings.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .. import params as _params
from .. import rotation
from .plant import Plant, PlantConfig

__all__ = ["SCENARIOS", "ScenarioResult", "hover_speeds", "scale_arm", "run", "names"]

ARM_SCALE = 5.0  # arm mass and inertia factor of 6.3 and 6.4
START_HEIGHT = 0.5  # m, thesis 6.2


def hover_speeds(prm: _params.Params) -> np.ndarray:
    """Rotor speeds [rad/s]: total thrust = total weight along +z_B, zero torque about the base CoM.

    Solves eqs 3.23-3.30 for the four squared speeds: rows thrust, roll (s_y f),
    pitch (-s_x f), yaw (-d k_tau w^2)."""
    r = prm["rotors"]
    s = np.asarray(r["positions"], dtype=float)
    d = np.asarray(r["spin"], dtype=float)
    a = np.vstack([np.full(4, r["k_t"]), r["k_t"] * s[:, 1], -r["k_t"] * s[:, 0], -d * r["k_tau"]])
    w2 = np.linalg.solve(a, np.array([prm.total_mass * prm["gravity"], 0.0, 0.0, 0.0]))
    if np.any(w2 < 0):
        raise ValueError("rotor layout cannot hover without torque about the base CoM")
    return np.sqrt(w2)


def scale_arm(prm: _params.Params, factor: float) -> _params.Params:
    """A copy with link 1 and link 2 masses and inertias multiplied by factor."""
    if not factor > 0:
        raise ValueError(f"factor must be > 0, got {factor}")
    d = prm.to_dict()
    for b in d["bodies"][1:]:
        b["mass"] *= factor
        b["inertia"] = (np.asarray(b["inertia"], dtype=float) * factor).tolist()
    return _params.Params.from_dict(d)


@dataclass
class ScenarioResult:
    name: str
    title: str
    t: np.ndarray        # (n,)
    xi: np.ndarray       # (n, 9)
    nu: np.ndarray       # (n, 8)
    nu_dot: np.ndarray   # (n, 8)
    u_B: np.ndarray      # (n, 8)
    params: _params.Params
    outcome: dict[str, float] = field(default_factory=dict)

    def euler(self) -> np.ndarray:
        """Base (roll, pitch, yaw) [rad] (``rotation.to_euler``), for readers who do not read quaternions."""
        return rotation.to_euler(self.xi[:, 3:7])

    def columns(self) -> dict[str, np.ndarray]:
        """Flat named columns for CSV."""
        cols: dict[str, np.ndarray] = {"t": self.t}
        for i, n in enumerate(["x", "y", "z", "qw", "qx", "qy", "qz", "theta1", "theta2"]):
            cols[n] = self.xi[:, i]
        for i, n in enumerate(["vx", "vy", "vz", "wx", "wy", "wz", "theta1_dot", "theta2_dot"]):
            cols[n] = self.nu[:, i]
        for i, n in enumerate(["ax", "ay", "az", "wx_dot", "wy_dot", "wz_dot", "theta1_ddot", "theta2_ddot"]):
            cols[n] = self.nu_dot[:, i]
        e = self.euler()
        cols["yaw"], cols["pitch"], cols["roll"] = e[:, 2], e[:, 1], e[:, 0]
        for i, n in enumerate(["fx_B", "fy_B", "fz_B", "tx_B", "ty_B", "tz_B", "tau_J1", "tau_J2"]):
            cols[n] = self.u_B[:, i]
        return cols


@dataclass(frozen=True)
class _Spec:
    title: str
    theta0: tuple[float, float]
    joint_torque: tuple[float, float]
    arm_scale: float
    duration: float
    outcome: Callable[["ScenarioResult"], dict[str, float]]


def _swing_outcome(res: ScenarioResult) -> dict[str, float]:
    th2 = res.xi[:, 8]
    e = res.euler()
    z = res.xi[:, 2]
    return {
        "theta2_start": float(th2[0]), "theta2_min": float(th2.min()), "theta2_max": float(th2.max()),
        "x_end": float(res.xi[-1, 0] - res.xi[0, 0]),
        "vx_end": float(res.nu[-1, 0]),
        "pitch_end": float(e[-1, 1]),
        "z_drop_end": float(z[-1] - z[0]),
        "z_rise_max": float(z.max() - z[0]),
        "vz_end": float(res.nu[-1, 2]),
        "az_end": float(res.nu_dot[-1, 2]),
    }


def _yaw_outcome(res: ScenarioResult) -> dict[str, float]:
    e = res.euler()
    thd = res.nu[:, 6]
    k = int(np.argmax(np.abs(thd)))
    dr = res.xi[:, 0:3] - res.xi[0, 0:3]
    return {
        "base_yaw_end": float(e[-1, 2]),
        "link1_yaw_end": float(e[-1, 2] + res.xi[-1, 7]),
        "theta1_end": float(res.xi[-1, 7]),
        "theta1_dot_peak": float(thd[k]), "t_peak": float(res.t[k]),
        "theta1_dot_end": float(thd[-1]),
        "theta1_ddot_end": float(res.nu_dot[-1, 6]),
        "base_position_max_dev": float(np.max(np.linalg.norm(dr, axis=1))),
    }


def _lift_outcome(res: ScenarioResult) -> dict[str, float]:
    out = _swing_outcome(res)
    out["theta2_end"] = float(res.xi[-1, 8])
    out["theta2_dot_peak"] = float(np.max(res.nu[:, 7]))
    out["theta2_dot_end"] = float(res.nu[-1, 7])
    return out


SCENARIOS: dict[str, _Spec] = {
    "6.1": _Spec("6.1 theta2(0) = -pi/2, no joint torque", (0.0, -np.pi / 2), (0.0, 0.0), 1.0, 1.2, _swing_outcome),
    "6.2": _Spec("6.2 joint 1 torque 0.1 N m", (0.0, 0.0), (0.1, 0.0), 1.0, 1.0, _yaw_outcome),
    "6.3": _Spec(f"6.3 theta2(0) = +pi/2, no joint torque (arm x{ARM_SCALE:g})", (0.0, np.pi / 2), (0.0, 0.0),
                 ARM_SCALE, 1.2, _swing_outcome),
    "6.4": _Spec(f"6.4 joint 2 torque 0.05 N m (arm x{ARM_SCALE:g})", (0.0, 0.0), (0.0, 0.05), ARM_SCALE, 1.0,
                 _lift_outcome),
}


def names() -> list[str]:
    return list(SCENARIOS)


def run(name: str, duration: float | None = None, dt: float = 1e-3, log_every: int = 10,
        params: _params.Params | None = None, config: PlantConfig | None = None) -> ScenarioResult:
    """Fly scenario ``name`` ("6.1" ... "6.4"); log every ``log_every`` steps of ``dt``."""
    if name not in SCENARIOS:
        raise ValueError(f"unknown scenario {name!r}; choose one of {', '.join(SCENARIOS)}")
    spec = SCENARIOS[name]
    duration = spec.duration if duration is None else float(duration)
    if not (duration > 0 and dt > 0 and log_every >= 1):
        raise ValueError("duration and dt must be > 0, log_every >= 1")
    prm = params or _params.default()
    if spec.arm_scale != 1.0:
        prm = scale_arm(prm, spec.arm_scale)
    w_hover = hover_speeds(prm)
    plant = Plant(prm, config or PlantConfig(),
                  xi=[0.0, 0.0, START_HEIGHT, 1.0, 0.0, 0.0, 0.0, spec.theta0[0], spec.theta0[1]],
                  rotor_w=w_hover)
    throttle = w_hover / prm["rotors"]["k_r"]
    n_log = int(round(duration / (dt * log_every)))
    t, xi, nu, nud, ub = (np.empty(n_log + 1), np.empty((n_log + 1, 9)), np.empty((n_log + 1, 8)),
                          np.empty((n_log + 1, 8)), np.empty((n_log + 1, 8)))
    for k in range(n_log + 1):
        if k:
            plant.step(throttle, spec.joint_torque, dt=dt, n=log_every)
        ev = plant.evaluate(throttle, spec.joint_torque)
        t[k], xi[k], nu[k], nud[k], ub[k] = plant.t, plant.xi, plant.nu, ev["nu_dot"], ev["u_B"]
    res = ScenarioResult(name, spec.title, t, xi, nu, nud, ub, prm)
    res.outcome = spec.outcome(res)
    return res
