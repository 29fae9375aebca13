"""Flights with the camera in the loop (``aerohook sim --camera``) and the thesis's ch. 6.5
experiment as a scenario (``aerohook sim --scenario camera_flips``).

The ch. 6.5 situation: one small marker seen from afar and off its normal, with motion blur,
is where the two poses of a square reproject alike and the thesis's single solution flipped
the marker's z axis. Here the vehicle takes off above a 10 cm marker, climbs to 1.8 m, moves
0.5 m to the side (the marker ~15 deg off the optical axis) and sways. Flown twice on the
firmware's own estimator with the same seed: ``single`` (the thesis's pose, every frame sent)
and ``pipeline`` (aerohook.vision). Figures: frames, poses sent, flipped poses sent, the
estimator's camera updates accepted / rejected (its chi-square gate), its attitude and position
error against the World's truth, and whether the flight stayed up.
"""
from __future__ import annotations

import math
import time

import numpy as np

from . import camera_model, marker_map, vehicle_pose
from .sim_camera import SimCamera

FLIPS_MAP = {"size": 0.10, "marker": [{"id": 0, "position": [0.0, 0.0, 0.0]}]}
# a field of ground markers around the take-off spot for the default flight
# (one under the camera of the vehicle standing at the origin, seen before take-off)
FIELD_MAP = {"size": 0.10, "marker": [{"id": k, "position": [0.3 * (k % 3) - 0.25, 0.3 * (k // 3) - 0.3, 0.0]}
                                      for k in range(9)]}


def _ramp(t: float, t0: float, t1: float, a: float, b: float) -> float:
    if t <= t0:
        return a
    if t >= t1:
        return b
    return a + (b - a) * (t - t0) / (t1 - t0)


def _angle_deg(qa, qb) -> float:
    d = abs(float(np.dot(qa, qb))) / (np.linalg.norm(qa) * np.linalg.norm(qb))
    return math.degrees(2.0 * math.acos(min(1.0, d)))


def fly(mode: str = "pipeline", seed: int = 0, duration: float = 14.0, mmap: marker_map.MarkerMap | None = None,
        cam: camera_model.CameraModel | None = None, plan: str = "flips", progress: bool = False) -> dict:
    """One flight with the camera in the loop; the figures as a dict."""
    from ..sim.sitl import Sitl, SitlConfig

    mmap = mmap or marker_map.parse(FLIPS_MAP if plan == "flips" else FIELD_MAP, "scenario map")
    cam = cam or camera_model.thesis_camera(1164, 874)  # the low-resolution detection stream
    ext = vehicle_pose.Extrinsic.from_params()
    sitl = Sitl(SitlConfig(seed=seed, camera_hz=0.0))
    simcam = SimCamera(mmap, cam, ext, mode=mode, seed=seed)
    d0 = sitl.diag()
    z0 = float(sitl.truth.xi[2])
    hover = 1.8 if plan == "flips" else 1.0
    att_err, pos_err = [], []
    crashed, armed = False, False
    n = int(round(duration * 1000))
    wall = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n, unit="ms", desc=f"camera {mode}", mininterval=0.5, leave=False)
    for k in range(n):
        t = k * 1e-3
        if k == 1000:
            sitl.arm()
        if k % 10 == 0:
            climb_end = 1.0 + (hover - z0) / 0.5
            if plan == "flips":
                x = _ramp(t, climb_end, climb_end + 3.0, 0.0, -0.5)
                y = 0.15 * math.sin(1.2 * (t - climb_end - 3.0)) if t > climb_end + 3.0 else 0.0
            else:
                x, y = 0.0, 0.0
            sitl.set_setpoint([x, y, _ramp(t, 1.0, climb_end, z0, hover)])
        simcam.step(sitl)
        tr = sitl.step()
        if k % 10 == 0:
            dg = sitl.diag_brief()
            armed = armed or dg["armed"]
            if t > 2.0:
                att_err.append(_angle_deg(dg["xi"][3:7], tr.xi[3:7]))
                pos_err.append(float(np.linalg.norm(dg["xi"][:3] - tr.xi[:3])))
            w, x_, y_, z_ = tr.xi[3:7]
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, 1 - 2 * (x_ * x_ + y_ * y_)))))
            if tilt > 45.0 or (armed and t > 5.0 and tr.xi[2] < z0 - 0.05):
                crashed = True
                break
        if bar is not None and k % 100 == 0:
            bar.update(100)
    if bar is not None:
        bar.close()
    d1 = sitl.diag()
    st = simcam.stats
    a = np.array(att_err) if att_err else np.array([np.nan])
    p = np.array(pos_err) if pos_err else np.array([np.nan])
    return {"mode": mode, "seed": seed, "simulated_s": round(sitl.t_us * 1e-6, 3), "armed": armed,
            "crashed": crashed, "frames": st.frames, "poses_sent": st.sent, "frames_not_sent": st.not_sent,
            "flipped_sent": st.flipped_sent,
            "camera_accepted": d1["est_accepted"][1] - d0["est_accepted"][1],
            "camera_rejected": d1["est_rejected"][1] - d0["est_rejected"][1],
            "est_att_err_rms_deg": float(np.sqrt(np.mean(a ** 2))), "est_att_err_max_deg": float(np.max(a)),
            "est_pos_err_rms_m": float(np.sqrt(np.mean(p ** 2))), "est_pos_err_max_m": float(np.max(p)),
            "sent_att_err_max_deg": float(max(st.att_err_sent_deg)) if st.att_err_sent_deg else None,
            "pipeline": simcam.pipe.c.as_dict() if mode == "pipeline" else None,
            "wall_s": round(time.perf_counter() - wall, 2)}


def camera_flips(seed: int = 0, duration: float = 14.0, progress: bool = False) -> dict:
    """The ch. 6.5 comparison: the same flight with the thesis's single-solution pose and with ours."""
    return {"single": fly("single", seed, duration, progress=progress),
            "pipeline": fly("pipeline", seed, duration, progress=progress)}
