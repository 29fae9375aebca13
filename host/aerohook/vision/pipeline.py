"""One camera frame -> what the vehicle is told: the pipeline shared by ``vision run`` and the
camera-in-the-loop simulation.

detect (both IPPE poses, priors from the vehicle's attitude) -> the ground markers fused into
one body pose -> a jump gate (a pose far from the last accepted one is held back; when the
next frames agree with each other on the new place the estimate is re-anchored and the
reset counter of VISION_POSITION_ESTIMATE steps, as MAVLink defines it for a discontinuity)
-> the pallet's pose from its markers through the body pose.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import camera_model, vehicle_pose
from .detect import MarkerDetector, rotation_angle
from .marker_map import MarkerMap


@dataclass
class FrameResult:
    body: vehicle_pose.BodyPose | None = None
    pallet: tuple[np.ndarray, np.ndarray] | None = None     # (p_WP, R_WP)
    pallet_ids: list[int] = field(default_factory=list)
    status: str = "no_marker"   # sent | no_marker | ambiguous | reprojection | jump | prior
    n_markers: int = 0
    rejected: int = 0


_COUNTER = {"sent": "poses_sent", "jump": "jump_rejected", "no_marker": "no_marker", "ambiguous": "ambiguous",
            "reprojection": "reprojection", "prior": "prior_disagrees"}


@dataclass
class PipelineCounters:
    frames: int = 0
    poses_sent: int = 0
    no_marker: int = 0
    ambiguous: int = 0
    reprojection: int = 0
    jump_rejected: int = 0
    prior_disagrees: int = 0
    resets: int = 0
    pallet_seen: int = 0
    markers_rejected: int = 0
    resolved_by_prior: int = 0

    def as_dict(self) -> dict:
        return dict(self.__dict__)


class Pipeline:
    def __init__(self, camera: camera_model.CameraModel, mmap: MarkerMap, ext: vehicle_pose.Extrinsic,
                 max_reproj_px: float = 1.5, jump_m: float = 0.15, jump_deg: float = 15.0, relock_frames: int = 3,
                 max_speed: float = 2.0, max_rate: float = 3.0, use_priors: bool = True,
                 track: bool = False) -> None:
        self.cam = camera
        self.map = mmap
        self.ext = ext
        self.det = MarkerDetector(camera, mmap.dictionary, 0.10, sizes=mmap.sizes(), max_reproj_px=max_reproj_px)
        self.jump_m, self.jump_rad = jump_m, math.radians(jump_deg)
        self.max_speed, self.max_rate = max_speed, max_rate
        self.relock_frames = relock_frames
        self.use_priors = use_priors
        self.reset_counter = 0
        self.c = PipelineCounters()
        self._last: tuple[float, np.ndarray, np.ndarray] | None = None    # (t, p_W, R_WB) accepted
        self._pending: list[tuple[float, np.ndarray, np.ndarray]] = []     # poses held back by the gate
        self._ground = {m.id: m for m in mmap.ground()}
        self._pallet = {m.id: m for m in mmap.pallet()}
        self.tracker = None
        if track:  # search around the predicted markers only (tracking.py)
            from .tracking import RoiTracker

            self.tracker = RoiTracker(self.det.detector, edge_fit=self.det.edge_fit)

    def _frame_camera(self, gray: np.ndarray) -> None:
        h, w = gray.shape[:2]
        if (w, h) != self.det.camera.size:
            self.det.set_camera(camera_model.for_frame(self.cam, w, h))

    def _gate(self, t: float, body: vehicle_pose.BodyPose) -> bool:
        """True: pass the pose on. A jump is held back; ``relock_frames`` consistent jumps re-anchor."""
        if self._last is None:
            return True
        t0, p0, R0 = self._last
        dt = max(t - t0, 0.0)
        dp = math.dist(body.p_W, p0)
        da = rotation_angle(R0, body.R_WB)
        if dp <= self.jump_m + self.max_speed * dt and da <= self.jump_rad + self.max_rate * dt:
            self._pending.clear()
            return True
        if self._pending:
            tp, pp, Rp = self._pending[-1]
            if math.dist(body.p_W, pp) > self.jump_m or rotation_angle(Rp, body.R_WB) > self.jump_rad:
                self._pending.clear()  # the held-back poses do not agree with each other
        self._pending.append((t, body.p_W, body.R_WB))
        if len(self._pending) >= self.relock_frames:
            self._pending.clear()
            self.reset_counter = (self.reset_counter + 1) & 0xFF
            self.c.resets += 1
            return True
        return False

    def process(self, gray: np.ndarray, t: float, R_WB_prior: np.ndarray | None = None,
                prior_sigma: float | None = None) -> FrameResult:
        """One frame exposed at ``t`` [s]; ``R_WB_prior`` the vehicle's attitude then (telemetry) if known,
        ``prior_sigma`` [rad] its standard deviation if known (the estimator's): the tighter, the more
        single-marker ambiguities it resolves and the smaller the disagreement it tolerates."""
        self.c.frames += 1
        self._frame_camera(gray)
        told = R_WB_prior is not None
        if R_WB_prior is None and self._last is not None and t - self._last[0] < 0.5:
            R_WB_prior = self._last[2]  # the previous frame's attitude
        tol = None if prior_sigma is None else min(max(4.0 * prior_sigma + math.radians(1.0), math.radians(2.0)),
                                                   self.det.prior_tol)
        priors = vehicle_pose.ground_priors(self.map, R_WB_prior, self.ext) \
            if (self.use_priors and R_WB_prior is not None) else None
        raw, refined = None, None
        if self.tracker is not None:
            raw = self.tracker.detect(gray)
            refined = self.tracker.refined
        det = self.det.process(gray, priors=priors, corners_ids=raw, prior_tol=tol, refined=refined)
        res = FrameResult(n_markers=len(det.markers), rejected=len(det.rejected))
        self.c.markers_rejected += len(det.rejected)
        self.c.resolved_by_prior += sum(m.by_prior for m in det.markers)
        ground = vehicle_pose.solve_rigid(det.markers, self._ground, self.det.camera, Kd=self.det.arrays)
        if ground is None:
            res.status = "reprojection" if det.rejected else "no_marker"
        elif ground.ambiguous:
            res.status = "ambiguous"
        elif ground.reproj_px > self.det.max_reproj_px:
            res.status = "reprojection"
        else:
            body = vehicle_pose.body_pose(ground, self.ext)
            gate = 2.0 * (self.det.prior_tol if tol is None else tol) + math.radians(2.0)
            if told and self.use_priors and rotation_angle(body.R_WB, R_WB_prior) > gate:
                res.status = "prior"  # the image says another attitude than the vehicle knows it has
            elif self._gate(t, body):
                res.body, res.status = body, "sent"
                self._last = (t, body.p_W, body.R_WB)
            else:
                res.status = "jump"
        counter = _COUNTER[res.status]
        setattr(self.c, counter, getattr(self.c, counter) + 1)
        # the pallet: through this frame's body pose, else the last accepted one (if recent)
        pallet = vehicle_pose.solve_rigid(det.markers, self._pallet, self.det.camera, Kd=self.det.arrays)
        if pallet is not None and not pallet.ambiguous and pallet.reproj_px <= self.det.max_reproj_px:
            body = res.body
            if body is None and self._last is not None and t - self._last[0] < 0.5:
                body = vehicle_pose.BodyPose(self._last[1], self._last[2], np.eye(6), 0.0, [])
            if body is not None:
                res.pallet = vehicle_pose.pallet_in_world(pallet, body, self.ext)
                res.pallet_ids = pallet.ids
                self.c.pallet_seen += 1
        return res


def mavlink_fields(body: vehicle_pose.BodyPose) -> tuple[list[float], list[float], list[float]]:
    """(x, y, z) NED, (roll, pitch, yaw) and the 21-float covariance of VISION_POSITION_ESTIMATE."""
    f = vehicle_pose.ned_pose(body.p_W, body.R_WB)
    return f[:3].tolist(), f[3:].tolist(), vehicle_pose.cov_upper21(body.cov_ned)


def pallet_fields(p_WP: np.ndarray, R_WP: np.ndarray) -> tuple[list[float], list[float]]:
    """LANDING_TARGET position (NED) and quaternion [w, x, y, z] of the pallet frame (FRD-like) in NED."""
    from .. import rotation

    from .. import frames

    q = frames.quat_enu_flu_to_ned_frd(rotation.from_matrix(R_WP))
    return frames.enu_to_ned(p_WP).tolist(), [float(v) for v in np.asarray(q).ravel()]


def rotation_from_quat(q) -> np.ndarray:
    """R(q) of a quaternion [w, x, y, z] (normalised first: telemetry is float32)."""
    from .. import rotation

    return rotation.to_matrix(rotation.normalize(np.asarray(q, float)))
