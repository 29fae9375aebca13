"""The acceptance scenarios with the whole firmware in the loop (``Sitl``):
the same figures as ``scenarios_flight`` (closed loop without the firmware), but
the vehicle is flown by the firmware's drivers, estimator, UAM controller, XH430
chain, ESC outputs and MAVLink node, from the chip simulators' registers.

Every flight starts on the ground like a real one: disarmed until ``ARM_AT`` (the
estimator converges on the camera), COMPONENT_ARM_DISARM over the USB link, a climb
at 0.5 m/s to 1 m, ``SETTLE_S`` of hover, then the scenario's own phase. Figures
come from the World's truth against the setpoint the firmware was given.

    hover           30 s, sensor noise + camera frames dropped / flipped: position RMS, yaw error
    step            1 m horizontal step: overshoot along the step, settling into 5 cm
    arm_sweep       joint 1 +-90 deg, joint 2 +-60 deg at 1 rad/s: base error with / without base feed-forward
    wind_gust       1-cosine gust along x_W: peak deviation, recovery
    pick_and_place  Monte Carlo of the firmware's mission over MAVLink, the World's plant perturbed
"""
from __future__ import annotations

import dataclasses
import math
import time
from typing import Any, Callable

import numpy as np

from .. import params as _params
from .. import rotation
from .closed_loop import perturbed_params
from .scenarios_flight import sweep_targets
from .sitl import Sitl, SitlConfig
from .sitl_mission import MissionPlan, run as run_mission
from .world import Wind

__all__ = ["SCENARIOS", "hover", "step", "arm_sweep", "wind_gust", "pick_and_place", "mission_cause",
           "FF_BASE", "FF_JOINT"]

FF_BASE, FF_JOINT = 1, 2  # AH_UAM_FF_BASE / AH_UAM_FF_JOINT (ah_uam_ctrl.h)
HOVER_Z = 1.0
ARM_AT = 1.0
CLIMB_SPEED = 0.5
SETTLE_S = 3.0
SCENARIO_AT = ARM_AT + HOVER_Z / CLIMB_SPEED + SETTLE_S  # the scenario's phase starts here [s]


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _with_vehicle(cfg: SitlConfig, vehicle: tuple[Any, dict[str, float]] | None) -> SitlConfig:
    """``cfg`` flying a vehicle overlay: (plant parameters, firmware parameters set over MAVLink)."""
    if vehicle is None:
        return cfg
    plant, fw = vehicle
    return dataclasses.replace(cfg, plant_params=plant, params={**cfg.params, **fw})


def _fly(cfg: SitlConfig, seconds: float,
         phase: Callable[[float], tuple[tuple[float, float, float], float, tuple[float, float]]],
         takeoff_yaw: float = 0.0, settle: float = SETTLE_S,
         spans: bool = True) -> tuple[Sitl, dict[str, np.ndarray], float]:
    """Take off, hover ``settle`` s, then ``phase(t - start) -> (position, yaw, joint targets)``
    for ``seconds``; returns the Sitl, the 100 Hz truth record of the phase (t, p, yaw,
    joints, joint rates) and the wall time. ``spans``: in compiled spans where the
    configuration allows (False: one step at a time, the same flight)."""
    sitl = Sitl(cfg)
    if not sitl.setup_ok:
        raise RuntimeError("the flight application refused its configuration")
    dt = cfg.dt_us * 1e-6
    start = ARM_AT + HOVER_Z / CLIMB_SPEED + settle
    n = int(round((start + seconds) / dt))
    rec: dict[str, list] = {"t": [], "p": [], "yaw": [], "joints": [], "joint_rates": [], "armed": []}
    z0 = float(sitl.truth.xi[2])
    last_sp = ((0.0, 0.0, z0), takeoff_yaw)
    sitl.set_setpoint(list(last_sp[0]), takeoff_yaw)
    last_joints = None
    wall0 = time.perf_counter()
    if spans and sitl._lockstep.usable():  # compiled spans: the commands go in as events at their steps
        from .sitl_flight_spans import fly_commands

        def command(k: int) -> tuple:
            t = k * dt
            if t < start:
                return (((0.0, 0.0, min(HOVER_Z, z0 + CLIMB_SPEED * (t - ARM_AT))) if t >= ARM_AT else None,
                         takeoff_yaw), (0.0, 0.0))
            p, yaw, joints = phase(t - start)
            return (tuple(float(v) for v in p), float(yaw)), (float(joints[0]), float(joints[1]))

        arm_k = next((k for k in range(n) if abs(k * dt - ARM_AT) < 0.5 * dt), None)
        s = fly_commands(sitl, n, command, last_sp, arm_k)
        ks = np.flatnonzero((np.arange(n) % 10 == 9) & ((np.arange(n) + 1) * dt > start))
        rec["t"] = [(k + 1) * dt - start for k in ks]
        rec["p"] = [s["xi"][k, 0:3] for k in ks]
        rec["yaw"] = [float(rotation.yaw(s["xi"][k, 3:7])) for k in ks]
        rec["joints"] = [s["xi"][k, 7:9] for k in ks]
        rec["joint_rates"] = [s["nu"][k, 6:8] for k in ks]
        rec["armed"] = [bool(s["armed"][k]) for k in ks]
        n = 0  # the step-by-step loop below has nothing left to do
    for k in range(n):
        t = k * dt
        if abs(t - ARM_AT) < 0.5 * dt:
            sitl.arm(True)
        if t < start:
            sp = ((0.0, 0.0, min(HOVER_Z, z0 + CLIMB_SPEED * (t - ARM_AT))) if t >= ARM_AT else last_sp[0],
                  takeoff_yaw)
            joints = (0.0, 0.0)
        else:
            p, yaw, joints = phase(t - start)
            sp = (tuple(float(v) for v in p), float(yaw))
            joints = (float(joints[0]), float(joints[1]))
        # the firmware holds what it was given: only changes are sent (as a ground station would)
        if sp != last_sp:
            sitl.set_setpoint(list(sp[0]), sp[1])
            last_sp = sp
        if joints != last_joints:
            sitl.set_joint_target(joints)
            last_joints = joints
        tr = sitl.step()
        if k % 10 == 9 and (k + 1) * dt > start:
            rec["t"].append((k + 1) * dt - start)
            rec["p"].append(tr.xi[0:3].copy())
            rec["yaw"].append(float(rotation.yaw(tr.xi[3:7])))
            rec["joints"].append(tr.xi[7:9].copy())
            rec["joint_rates"].append(tr.nu[6:8].copy())
            rec["armed"].append(sitl.diag_brief()["armed"])
    wall = time.perf_counter() - wall0
    out = {k: np.array(v, dtype=np.float64) for k, v in rec.items()}
    return sitl, out, wall


def _common(sitl: Sitl, rec: dict[str, np.ndarray], wall: float, seconds: float) -> dict[str, Any]:
    d = sitl.diag()
    sim_s = SCENARIO_AT + seconds
    return {"firmware_in_the_loop": True, "seed": sitl.cfg.seed, "wall_s": wall, "realtime_factor": sim_s / wall,
            "armed_throughout": bool(rec["armed"].all()), "failsafe": d["failsafe"],
            "estimator_gated": d["est_gated"], "estimator_invalid": d["est_invalid"],
            "camera_updates": d["camera_updates"], "camera_frames": dict(sitl.camera_frames)}


def hover(seconds: float = 30.0, *, seed: int = 0, camera_faults: bool = True, p_drop: float = 0.10,
          p_flip: float = 0.10, yaw: float = math.radians(45.0),
          joints=(math.radians(30.0), math.radians(45.0)), vehicle=None) -> dict[str, Any]:
    """Hover ``seconds`` at 1 m with yaw ``yaw`` and the arm held out, on the firmware's
    estimator (IMU / camera noise; camera frames dropped (and flipped with ``p_flip``)
    when ``camera_faults``).

    A flipped frame is an outlier for the estimator's gate; the divergence failsafe reads
    the smallest test ratio of the last 8 frames (vehicle_io.h ``sustained_ratio``), so
    single flips do not land the vehicle."""
    cfg = _with_vehicle(SitlConfig(seed=seed, camera_p_drop=p_drop if camera_faults else 0.0,
                                   camera_p_flip=p_flip if camera_faults else 0.0), vehicle)
    target = np.array([0.0, 0.0, HOVER_Z])
    sitl, r, wall = _fly(cfg, seconds, lambda t: ((0.0, 0.0, HOVER_Z), yaw, joints), takeoff_yaw=yaw)
    err = np.linalg.norm(r["p"] - target, axis=1)
    yaw_err = np.abs([_wrap(a - yaw) for a in r["yaw"]])
    rms = float(np.sqrt(np.mean(err ** 2)))
    out = {"scenario": "hover", "seconds": seconds, "camera_faults": camera_faults,
           "camera_p_drop": cfg.camera_p_drop, "camera_p_flip": cfg.camera_p_flip,
           "position_rms_m": rms, "position_max_m": float(err.max()),
           "yaw_err_max_deg": math.degrees(float(yaw_err.max())),
           "yaw_err_rms_deg": math.degrees(float(np.sqrt(np.mean(yaw_err ** 2)))),
           **_common(sitl, r, wall, seconds)}
    out["pass"] = bool(out["armed_throughout"] and rms < 0.03 and out["yaw_err_max_deg"] < 2.0)
    return out


def step(distance: float = 1.0, direction=(1.0, 0.0), seconds: float = 6.0, *, seed: int = 0,
         band: float = 0.05, vehicle=None) -> dict[str, Any]:
    """From hover at (0, 0, 1) the position setpoint jumps by ``distance`` along
    ``direction``; overshoot along the step, last time outside a ``band`` ball."""
    u = np.array([direction[0], direction[1], 0.0], dtype=np.float64)
    u /= np.linalg.norm(u)
    start = np.array([0.0, 0.0, HOVER_Z])
    target = start + distance * u
    tgt = tuple(float(v) for v in target)
    sitl, r, wall = _fly(_with_vehicle(SitlConfig(seed=seed), vehicle), seconds, lambda t: (tgt, 0.0, (0.0, 0.0)))
    along = (r["p"] - start) @ u
    overshoot = float(max(0.0, along.max() - distance) / distance)
    outside = np.nonzero(np.linalg.norm(r["p"] - target, axis=1) > band)[0]
    settle = float(r["t"][outside[-1]]) if outside.size else 0.0
    if outside.size and outside[-1] == len(r["t"]) - 1:
        settle = float("inf")
    out = {"scenario": "step", "distance_m": distance, "overshoot": overshoot, "settling_s": settle,
           "settle_band_m": band, "altitude_dev_max_m": float(np.abs(r["p"][:, 2] - HOVER_Z).max()),
           "final_error_m": float(np.linalg.norm(r["p"][-1] - target)), **_common(sitl, r, wall, seconds)}
    out["pass"] = bool(out["armed_throughout"] and overshoot < 0.10 and settle < 3.0)
    return out


# Pose sources of the arm sweep: a motion-capture system (the lab set-up UAM
# manipulation experiments fly in: 100 Hz, 0.5 mm, 1 mrad) or the vehicle's own
# marker camera (SitlConfig's 30 Hz, 3 mm, 2 mrad). The estimator's camera noise
# parameters are set to the source's, as a user tunes EST_CAM_STD / EST_CAM_ATT_STD.
POSE_SOURCES: dict[str, dict[str, float]] = {
    "mocap": {"camera_hz": 100.0, "camera_pos_sigma": 0.0005, "camera_att_sigma": 0.001},
    "camera": {"camera_hz": 30.0, "camera_pos_sigma": 0.003, "camera_att_sigma": 0.002},
}
SWEEP_SETTLE_S = 8.0  # the climb's integrator transient (~2 mm in z) has decayed to < 0.1 mm


def arm_sweep(seconds: float = 14.0, *, seed: int = 0, pose_source: str = "mocap",
              also_camera: bool = True, vehicle=None) -> dict[str, Any]:
    """Joint 1 +-90 deg and joint 2 +-60 deg (the firmware's 1 rad/s joint trajectory)
    while hovering, with the base feed-forward on and off (the joint feed-forward stays
    on); the figure is the largest base position error during the sweep.

    Flown on the firmware's estimator with ``pose_source`` (POSE_SOURCES). The arm's
    disturbance is a few millimetres: with the 30 Hz marker camera the estimator's own
    hover error (~4 mm max with the arm still) is of the same size, so the pass figure
    is taken on motion capture, and the camera figures are reported beside it
    (``also_camera``)."""
    if pose_source not in POSE_SOURCES:
        raise ValueError(f"pose_source must be one of {sorted(POSE_SOURCES)}, got {pose_source!r}")
    out: dict[str, Any] = {"scenario": "arm_sweep", "seconds": seconds, "pose_source": pose_source}
    sources = [pose_source] + (["camera"] if also_camera and pose_source != "camera" else [])
    for src in sources:
        src_cfg = POSE_SOURCES[src]
        tag = "" if src == pose_source else f"_{src}"
        for ff, key in ((FF_BASE | FF_JOINT, "ff"), (FF_JOINT, "no_ff")):
            for sweep in (True, False):
                if not sweep and src != pose_source:
                    continue
                cfg = _with_vehicle(SitlConfig(seed=seed, feedforward=ff, **src_cfg,
                                               params={"EST_CAM_STD": src_cfg["camera_pos_sigma"],
                                                       "EST_CAM_ATT_STD": src_cfg["camera_att_sigma"]}), vehicle)
                sitl, r, wall = _fly(cfg, seconds, lambda t, sw=sweep: (
                    (0.0, 0.0, HOVER_Z), 0.0, sweep_targets(t) if sw else (0.0, 0.0)), settle=SWEEP_SETTLE_S)
                e = r["p"] - np.array([0.0, 0.0, HOVER_Z])
                err = np.linalg.norm(e, axis=1)
                if not sweep:  # the same flight with the arm held still: the estimator's floor
                    out[f"base_err_max_still_{key}_m"] = float(err.max())
                    continue
                out[f"base_err_max_{key}{tag}_m"] = float(err.max())
                out[f"base_err_rms_{key}{tag}_m"] = float(np.sqrt(np.mean(err ** 2)))
                if tag:
                    continue
                out[f"joint1_range_deg_{key}"] = [math.degrees(r["joints"][:, 0].min()),
                                                  math.degrees(r["joints"][:, 0].max())]
                out[f"joint2_range_deg_{key}"] = [math.degrees(r["joints"][:, 1].min()),
                                                  math.degrees(r["joints"][:, 1].max())]
                out[f"joint_rate_max_{key}"] = [float(np.abs(r["joint_rates"][:, 0]).max()),
                                                float(np.abs(r["joint_rates"][:, 1]).max())]
                out[f"armed_throughout_{key}"] = bool(r["armed"].all())
                out[f"wall_s_{key}"] = wall
        ratio = out[f"base_err_max_no_ff{tag}_m"] / max(out[f"base_err_max_ff{tag}_m"], 1e-12)
        out[f"ratio_no_ff_over_ff{tag}"] = ratio
    out["firmware_in_the_loop"] = True
    out["pass"] = bool(out["armed_throughout_ff"] and out["armed_throughout_no_ff"]
                       and out["base_err_max_ff_m"] < 0.05 and out["ratio_no_ff_over_ff"] >= 2.0)
    return out


def wind_gust(amp: float = 3.0, duration: float = 2.0, start: float = 2.0, seconds: float = 10.0, *,
              seed: int = 0, band: float = 0.02, vehicle=None) -> dict[str, Any]:
    """A 1-cosine gust of peak ``amp`` [m/s] along x_W ``start`` s into the hover: the
    largest deviation and the time after the gust until the vehicle stays within ``band``."""
    wind = Wind(gust_amp_W=(amp, 0.0, 0.0), gust_start=SCENARIO_AT + start, gust_duration=duration)
    target = np.array([0.0, 0.0, HOVER_Z])
    sitl, r, wall = _fly(_with_vehicle(SitlConfig(seed=seed, wind=wind), vehicle), seconds,
                         lambda t: ((0.0, 0.0, HOVER_Z), 0.0, (0.0, 0.0)))
    err = np.linalg.norm(r["p"] - target, axis=1)
    outside = np.nonzero(err > band)[0]
    back = float(max(0.0, r["t"][outside[-1]] - (start + duration))) if outside.size else 0.0
    out = {"scenario": "wind_gust", "gust_amp_mps": amp, "peak_deviation_m": float(err.max()),
           "recovery_s": back, "band_m": band, "rms_m": float(np.sqrt(np.mean(err ** 2))),
           **_common(sitl, r, wall, seconds)}
    out["pass"] = bool(out["armed_throughout"] and err[-1] < band)
    return out


def mission_cause(r: dict[str, Any]) -> str:
    """Why a firmware-in-the-loop mission (sitl_mission.fly_mission's figures) did not succeed."""
    last = r["phases"][-1][1] if r["phases"] else "idle"
    aborts = [s for _, s in r["texts"] if s.startswith("Mission abort")]
    if r["crashed"]:
        strikes = r.get("pallet_strikes", 0)
        if strikes:  # a foot on the resting pallet's body (ah_world.h: it is an obstacle)
            what = "landed on the pallet" if r.get("landed_on_pallet") else f"a foot struck the pallet ({strikes}x)"
            return (f"crashed: {what} (tilt {r['max_tilt_deg']:.0f} deg, "
                    f"touchdown {r['max_touchdown_speed_m_s']:.2f} m/s)")
        hook = r.get("pallet_hook_touches", 0)
        on_pallet = f"; the hook touched the pallet {hook}x" if hook else ""
        return (f"crashed (tilt {r['max_tilt_deg']:.0f} deg, touchdown {r['max_touchdown_speed_m_s']:.2f} m/s"
                f"{on_pallet})")
    if aborts:
        return f"{aborts[0]} (last phase {last})"
    for flag, what in (("caught", "caught"), ("carried", "lifted"), ("placed", "placed")):
        if not r[flag]:
            return f"pallet not {what} (last phase {last})"
    if not r["placed_within_tol"]:
        return f"placed {r['place_error_m'] * 100:.1f} cm from the target"
    if not r["mission_done"]:
        return f"mission not done in time (last phase {last})"
    if not r["mission_success_reported"]:
        return "firmware did not report success"
    return "unknown"


def pick_and_place(runs: int = 100, *, seed: int = 0, perturb: float = 0.10, pallet_offset: float = 0.20,
                   nominal=(1.0, 0.0, 0.0), progress: Callable[[int, dict], None] | None = None) -> dict[str, Any]:
    """Monte Carlo of the firmware's mission commanded over MAVLink: run i (seed + i) has
    the World's bodies' masses and inertias, k_t and the pallet mass scaled by
    independent factors in [1 - perturb, 1 + perturb] (the firmware keeps its nominal
    model), the pallet uniformly within ``pallet_offset`` of ``nominal`` with a random
    heading (the mission is told where it is) and that seed's sensor noise."""
    results, failures = [], []
    nominal_params = _params.default()
    wall0 = time.perf_counter()
    for i in range(runs):
        rng = np.random.default_rng(seed + i)
        plant, factors = perturbed_params(rng, perturb, nominal_params) if perturb > 0 else (nominal_params, {})
        rad, a = pallet_offset * math.sqrt(rng.uniform()), rng.uniform(0.0, 2.0 * math.pi)
        pallet = (nominal[0] + rad * math.cos(a), nominal[1] + rad * math.sin(a), nominal[2])
        plan = MissionPlan(pallet=pallet, pallet_yaw=float(rng.uniform(-0.5, 0.5)))
        res = run_mission(plan, SitlConfig(seed=seed + i, plant_params=plant))
        res["factors"] = factors
        results.append(res)
        if not res["success"]:
            failures.append({"seed": seed + i, "cause": mission_cause(res), "pallet": res["pallet_start_m"],
                             "factors": factors, "phases": res["phases"][-3:], "place_error_m": res["place_error_m"]})
        if progress is not None:
            progress(i, res)
    ok = [r for r in results if r["success"]]
    errs = np.array([r["place_error_m"] for r in results if r["placed"]])
    crashes = sum(r["crashed"] for r in results)
    return {"scenario": "pick_and_place", "firmware_in_the_loop": True, "runs": runs, "successes": len(ok),
            "success_rate": len(ok) / runs, "crashes": crashes,
            "pallet_strikes": sum(r["pallet_strikes"] for r in results),          # feet on the pallet's body
            "pallet_hook_touches": sum(r["pallet_hook_touches"] for r in results),
            "place_error_max_m": float(errs.max()) if errs.size else float("nan"),
            "place_error_mean_m": float(errs.mean()) if errs.size else float("nan"),
            "mission_s_mean": float(np.mean([r["duration_s"] for r in results])),
            "wall_s": time.perf_counter() - wall0,
            "k_t_factor_range": [min(r["factors"].get("k_t", 1.0) for r in results),
                                 max(r["factors"].get("k_t", 1.0) for r in results)],
            "plant_factors": [r["factors"] for r in results],
            "failures": failures,
            "pass": bool(len(ok) >= math.ceil(0.95 * runs) and crashes == 0)}


SCENARIOS: dict[str, Callable[..., dict[str, Any]]] = {
    "hover": hover, "step": step, "arm_sweep": arm_sweep, "wind_gust": wind_gust, "pick_and_place": pick_and_place}
