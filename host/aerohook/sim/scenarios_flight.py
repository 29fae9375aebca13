"""Flight scenarios of issue 8 on the closed loop without the firmware process
(aerohook.sim.closed_loop): each function flies one and returns the figures of the
issue's Done-when as a flat dict (floats / bools / strings, JSON-ready), so that
``aerohook sim --scenario NAME`` can write them to summary.json.

    hover           position RMS and yaw error over 30 s (estimator + sensor noise + camera faults)
    step            1 m horizontal step: overshoot, 5 cm settling time
    arm_sweep       joint 1 +-90 deg at 1 rad/s, joint 2 +-60 deg: base error with / without feed-forward
    wind_gust       1-cosine gust: peak deviation and recovery
    pick_and_place  Monte Carlo of the firmware mission (closed_loop.run_mission)
"""
from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from .. import rotation
from .closed_loop import ClosedLoop, run_mission
from .world import Wind

__all__ = ["SCENARIOS", "hover", "step", "arm_sweep", "wind_gust", "pick_and_place"]

HOVER_Z = 1.0


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def hover(seconds: float = 30.0, *, estimator: bool = True, camera_faults: bool = True, seed: int = 0,
          yaw: float = math.radians(45.0), joints=(math.radians(30.0), math.radians(45.0)),
          vehicle=None) -> dict[str, Any]:
    """Hover with the arm held out; the controller on the estimate (sensor noise, and
    camera frames dropped (10 %) and flipped (2 %) when ``camera_faults``)."""
    models = {"cam.p_drop": 0.10, "cam.p_flip": 0.02} if camera_faults else {}
    loop = ClosedLoop(vehicle, vehicle, seed=seed, pallet_pos=None, estimator=estimator, sensor_models=models)
    target = np.array([0.0, 0.0, HOVER_Z])
    loop.hover(target, yaw, joints)
    r = loop.run(seconds, lambda t, lp: (target, yaw, joints))
    err = np.linalg.norm(r.xi[:, :3] - target, axis=1)
    yaw_err = np.abs(_wrap(rotation.yaw(r.xi[:, 3:7]) - yaw))
    rms = float(np.sqrt(np.mean(err ** 2)))
    return {"scenario": "hover", "seconds": seconds, "estimator": estimator, "camera_faults": camera_faults,
            "position_rms_m": rms, "position_max_m": float(err.max()), "yaw_err_max_deg": math.degrees(yaw_err.max()),
            "estimate_err_rms_m": float(np.sqrt(np.mean(np.sum(r.est_err ** 2, axis=1)))),
            "error": r.error, "pass": bool(not r.error and rms < 0.03 and math.degrees(yaw_err.max()) < 2.0)}


def step(distance: float = 1.0, direction=(1.0, 0.0), seconds: float = 6.0, *, estimator: bool = False,
         seed: int = 0, band: float = 0.05, vehicle=None) -> dict[str, Any]:
    """A horizontal position step from hover; overshoot along the step, settling
    into a ``band`` ball around the target."""
    u = np.array([direction[0], direction[1], 0.0])
    u /= np.linalg.norm(u)
    start = np.array([0.0, 0.0, HOVER_Z])
    target = start + distance * u
    loop = ClosedLoop(vehicle, vehicle, seed=seed, pallet_pos=None, estimator=estimator)
    loop.hover(start)
    r = loop.run(seconds, lambda t, lp: (target, 0.0, (0.0, 0.0)))
    along = (r.xi[:, :3] - start) @ u
    overshoot = float(max(0.0, along.max() - distance) / distance)
    outside = np.nonzero(np.linalg.norm(r.xi[:, :3] - target, axis=1) > band)[0]
    settle = float(r.t[outside[-1]]) if outside.size else 0.0   # the step is applied at t = 0
    if outside.size and outside[-1] == len(r.t) - 1:
        settle = float("inf")
    return {"scenario": "step", "distance_m": distance, "overshoot": overshoot, "settling_s": settle,
            "altitude_dev_max_m": float(np.abs(r.xi[:, 2] - HOVER_Z).max()), "error": r.error,
            "pass": bool(not r.error and overshoot < 0.10 and settle < 3.0)}


def sweep_targets(t: float, amp1: float = math.radians(90.0), amp2: float = math.radians(60.0)) -> tuple[float, float]:
    """Square waves that the controller's joint trajectory turns into 1 rad/s ramps;
    the half periods exceed the ramp times so every leg completes."""
    return (amp1 if int(t / 3.5) % 2 == 0 else -amp1), (amp2 if int(t / 2.5) % 2 == 0 else -amp2)


def arm_sweep(seconds: float = 14.0, *, seed: int = 0, estimator: bool = False, vehicle=None) -> dict[str, Any]:
    """Joint 1 +-90 deg and joint 2 +-60 deg while hovering, with the inverse-dynamics
    feed-forward on and off; the figure is the largest base position error."""
    out: dict[str, Any] = {"scenario": "arm_sweep"}
    target = np.array([0.0, 0.0, HOVER_Z])
    for ff in (True, False):
        loop = ClosedLoop(vehicle, vehicle, seed=seed, pallet_pos=None, estimator=estimator, base_ff=ff)
        loop.hover(target)
        r = loop.run(seconds, lambda t, lp: (target, 0.0, sweep_targets(t)), log_every=1)
        key = "ff" if ff else "no_ff"
        out[f"base_err_max_{key}_m"] = float(np.linalg.norm(r.xi[:, :3] - target, axis=1).max())
        out[f"joint1_range_deg_{key}"] = [math.degrees(r.xi[:, 7].min()), math.degrees(r.xi[:, 7].max())]
        out[f"joint2_range_deg_{key}"] = [math.degrees(r.xi[:, 8].min()), math.degrees(r.xi[:, 8].max())]
        out[f"joint_rate_max_{key}"] = [float(np.abs(r.nu[:, 6]).max()), float(np.abs(r.nu[:, 7]).max())]
        out["error"] = out.get("error", "") or r.error
    out["ratio_no_ff_over_ff"] = out["base_err_max_no_ff_m"] / max(out["base_err_max_ff_m"], 1e-12)
    out["pass"] = bool(not out["error"] and out["base_err_max_ff_m"] < 0.05 and out["ratio_no_ff_over_ff"] >= 2.0)
    return out


def wind_gust(amp: float = 3.0, duration: float = 2.0, start: float = 2.0, seconds: float = 10.0, *,
              seed: int = 0, estimator: bool = False, band: float = 0.01, vehicle=None) -> dict[str, Any]:
    """A 1-cosine gust of peak ``amp`` [m/s] along x_W while hovering: the largest
    deviation and the time after the gust's end until the vehicle is back within
    ``band`` for good."""
    wind = Wind(gust_amp_W=(amp, 0.0, 0.0), gust_start=start, gust_duration=duration)
    target = np.array([0.0, 0.0, HOVER_Z])
    loop = ClosedLoop(vehicle, vehicle, seed=seed, pallet_pos=None, estimator=estimator, wind=wind)
    loop.hover(target)
    r = loop.run(seconds, lambda t, lp: (target, 0.0, (0.0, 0.0)))
    err = np.linalg.norm(r.xi[:, :3] - target, axis=1)
    outside = np.nonzero(err > band)[0]
    back = float(max(0.0, r.t[outside[-1]] - (start + duration))) if outside.size else 0.0
    return {"scenario": "wind_gust", "gust_amp_mps": amp, "peak_deviation_m": float(err.max()),
            "recovery_s": back, "rms_m": float(np.sqrt(np.mean(err ** 2))), "error": r.error,
            "pass": bool(not r.error and outside.size < len(err) and err[-1] < band)}


def pick_and_place(runs: int = 100, *, seed: int = 0, estimator: bool = False, full: bool = True,
                   progress: Callable[[int, Any], None] | None = None) -> dict[str, Any]:
    """Monte Carlo: +-10 % on the plant's masses, inertias and k_t, the pallet within
    0.2 m of the nominal; success = caught, carried, placed within 10 cm, no crash."""
    results = []
    for i in range(runs):
        res = run_mission(seed + i, estimator=estimator, full=full)
        results.append(res)
        if progress is not None:
            progress(i, res)
    ok = [r for r in results if r.success]
    errs = np.array([r.place_error for r in results if r.placed])
    return {"scenario": "pick_and_place", "runs": runs, "successes": len(ok), "success_rate": len(ok) / runs,
            "crashes": sum(r.crashed for r in results),
            "place_error_max_m": float(errs.max()) if errs.size else float("nan"),
            "place_error_mean_m": float(errs.mean()) if errs.size else float("nan"),
            "mission_s_mean": float(np.mean([r.duration for r in results])),
            "failures": [{"seed": seed + i, "cause": r.cause, "factors": r.factors}
                         for i, r in enumerate(results) if not r.success],
            "pass": bool(len(ok) >= math.ceil(0.95 * runs) and not any(r.crashed for r in results))}


SCENARIOS: dict[str, Callable[..., dict[str, Any]]] = {
    "hover": hover, "step": step, "arm_sweep": arm_sweep, "wind_gust": wind_gust, "pick_and_place": pick_and_place}
