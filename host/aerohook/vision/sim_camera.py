"""Camera in the loop of the lockstep SITL: what the IMX519 would see from the simulated pose,
through the same vision pipeline, into the firmware's companion link.

Each frame (``fps``): the marker map rendered (``scene``/``render``: the camera model's K and
distortion) from the World's true pose, with exposure blur from the true motion (the views at
``blur_samples`` instants across ``exposure_s``, the body moved by its true velocity and rate)
and sensor noise; the pipeline's result is delivered ``latency_s`` later (the Pi's processing)
as VISION_POSITION_ESTIMATE stamped with the exposure time on the firmware's clock (the SITL's
clock is the vehicle's, as TIMESYNC makes it on the real link).

``mode="pipeline"``: aerohook.vision.pipeline (both IPPE poses, the vehicle's attitude as the
prior, ambiguous / badly reprojected markers not sent, jump gate). ``mode="single"``: what the
thesis did (ch. 5.1, 6.5): one solvePnP(SOLVEPNP_IPPE_SQUARE) solution of the first marker in
view, sent whatever it looks like.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from . import camera_model, vehicle_pose
from .detect import rotation_angle
from .marker_map import MarkerMap
from .pipeline import Pipeline, mavlink_fields, rotation_from_quat
from .scene import Scene
from .sources import Frame, open_source


def _rotvec_matrix(v) -> np.ndarray:
    return cv2.Rodrigues(np.asarray(v, float).reshape(3, 1))[0]


@dataclass
class CameraStats:
    frames: int = 0
    sent: int = 0
    not_sent: int = 0
    flipped_sent: int = 0        # a sent attitude > 10 deg from the truth at exposure
    att_err_sent_deg: list = field(default_factory=list)


class SimCamera:
    def __init__(self, mmap: MarkerMap, cam: camera_model.CameraModel, ext: vehicle_pose.Extrinsic,
                 mode: str = "pipeline", fps: float = 10.0, exposure_s: float = 0.008, latency_s: float = 0.06,
                 noise_sigma: float = 2.0, blur_samples: int = 3, seed: int = 0) -> None:
        if mode not in ("pipeline", "single"):
            raise ValueError(f"mode must be 'pipeline' or 'single', got {mode!r}")
        self.map, self.cam, self.ext, self.mode = mmap, cam, ext, mode
        self.period_us = int(round(1e6 / fps))
        self.exposure_s, self.latency_us = exposure_s, int(round(latency_s * 1e6))
        self.noise, self.blur_samples = noise_sigma, max(1, blur_samples)
        self.rng = np.random.default_rng(seed)
        self.scene = Scene(mmap)
        self.pipe = Pipeline(cam, mmap, ext)
        self.source = open_source("sim")
        self.stats = CameraStats()
        self._next_us = 0
        self._outbox: list[tuple[int, bytes]] = []   # (deliver at, packed VISION_POSITION_ESTIMATE)
        self._mav = None

    def _exposure_poses(self, xi, nu) -> list[tuple[np.ndarray, np.ndarray]]:
        p = np.asarray(xi[:3], float)
        R = rotation_from_quat(xi[3:7])
        v, w = np.asarray(nu[:3], float), np.asarray(nu[3:6], float)
        out = []
        for s in np.linspace(-0.5, 0.5, self.blur_samples) * self.exposure_s if self.blur_samples > 1 else [0.0]:
            out.append((p + v * s, R @ _rotvec_matrix(w * s)))  # omega in {B}: R(t) = R exp([w]x t)
        return out

    def _single(self, gray: np.ndarray):
        """The thesis's pose: first marker, one IPPE solution, no checks (body pose or None)."""
        det = self.pipe.det
        h, w = gray.shape[:2]
        if (w, h) != det.camera.size:
            det.set_camera(camera_model.for_frame(self.cam, w, h))
        corners, ids = det.detect_raw(gray)
        if ids is None:
            return None
        for c, i in zip(corners, ids.ravel()):
            mm = self.map.markers.get(int(i))
            if mm is None or mm.pallet:
                continue
            from .detect import square_points

            ok, rvec, tvec = cv2.solvePnP(square_points(mm.size), c.reshape(4, 2).astype(np.float64),
                                          det.camera.k_array(), det.camera.dist_array(), flags=cv2.SOLVEPNP_IPPE_SQUARE)
            if not ok:
                return None
            rv, tv = vehicle_pose._to_frame(rvec.ravel(), tvec.ravel(), mm)
            pose = vehicle_pose.RigidPose(rv, tv, 0.0, [int(i)], False, np.eye(6) * 1e-6)
            return vehicle_pose.body_pose(pose, self.ext)
        return None

    def step(self, sitl) -> None:
        """Call once per SITL step (``Sitl.run_for(each=...)``): frames due are taken, results due delivered."""
        from ..sim.sitl import LINK_COMPANION

        now = sitl.t_us
        while self._outbox and self._outbox[0][0] <= now:
            sitl.send(LINK_COMPANION, self._outbox.pop(0)[1])
        if now < self._next_us:
            return
        self._next_us += self.period_us
        tr = sitl.truth
        xi, nu = tr.xi.tolist(), tr.nu.tolist()
        img = self.scene.view_blurred(self.cam, self._exposure_poses(xi, nu), self.ext, noise_sigma=self.noise,
                                      rng=self.rng, ss=1)
        # through the ``sim`` frame source, as a camera's frames would come
        self.source.push(Frame(self.stats.frames, now * 1e-6, img, now * 1e-6))
        for frame in self.source:
            self._process(sitl, frame, xi)

    def _process(self, sitl, frame: Frame, xi) -> None:
        now, img = int(round(frame.t * 1e6)), frame.image
        self.stats.frames += 1
        if self.mode == "single":
            body = self._single(img)
        else:
            # the attitude prior: the firmware's estimate (what ATTITUDE_QUATERNION tells the Pi)
            dg = sitl.diag()
            q = dg["xi"][3:7]
            ok = sitl.cfg.state_source == "estimator" and np.dot(q, q) > 0.5
            prior = rotation_from_quat(q) if ok else None
            sigma = float(np.max(dg["att_std"])) if ok and dg["converged"] else None
            body = self.pipe.process(img, now * 1e-6, prior, sigma).body
        if body is None:
            self.stats.not_sent += 1
            return
        err = math.degrees(rotation_angle(body.R_WB, rotation_from_quat(xi[3:7])))
        self.stats.sent += 1
        self.stats.att_err_sent_deg.append(err)
        self.stats.flipped_sent += err > 10.0
        p, rpy, cov = mavlink_fields(body)
        if self._mav is None:
            self._mav = sitl.pi  # the SITL's companion-side MAVLink sender (system 1, VIO component)
        m = self._mav.vision_position_estimate_encode(now, *p, *rpy, cov, self.pipe.reset_counter)
        self._outbox.append((now + self.latency_us, m.pack(self._mav)))
