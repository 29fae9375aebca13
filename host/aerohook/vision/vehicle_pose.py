"""From detected markers to the vehicle: body pose in {W} and the pallet's pose.

Every marker of one rigid set (the ground markers in {W}, or the pallet's markers in the
pallet frame) in view is used at once: all their corners go into one PnP problem, refined
by Levenberg-Marquardt (compiled: csrc/ah_vis_pose.c) from the most reliable marker's pose, or, when
every marker is ambiguous, from both IPPE solutions of the best one and from SQPnP (Terzakis &
Lourakis, ECCV 2020); the lowest reprojection error wins, and another minimum with another
attitude that reprojects nearly as well makes the set ambiguous. Markers spread over the ground
are not ambiguous together even when each is alone; a single ambiguous marker gives no pose.

Chain (X_A = R_AB X_B + t_AB): T_CW from PnP, T_WC = T_CW^-1, T_WB = T_WC T_CB with the
camera->body extrinsic T_BC of the vehicle parameters ([camera] position_B, q_BC).

Covariance: first-order, sigma^2 (J^T J)^-1 with J the reprojection Jacobian of the six
pose parameters (the derivative ``projectPoints`` gives) and sigma the residual's standard deviation (floored),
so it grows with range and with the residuals; propagated to the MAVLink pose (NED
position, roll pitch yaw of FRD) by its closed-form Jacobian.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from . import _vis
from .camera_model import CameraModel
from .detect import Marker
from .marker_map import MapMarker, MarkerMap, corners_in_parent, transform

SIGMA_FLOOR_PX = 0.3  # corner noise never assumed below this (sub-pixel refinement's real accuracy)


@dataclass
class Extrinsic:
    R_BC: np.ndarray   # camera -> body rotation
    p_B: np.ndarray    # camera centre in {B} [m]

    @classmethod
    def from_params(cls, params=None) -> "Extrinsic":
        from .. import params as _params

        c = (params or _params.default()).to_dict()["camera"]
        m = MapMarker(0, 1.0, tuple(c["position_B"]), tuple(c["q_BC"]))
        R, p = transform(m)
        return cls(R, p)


@dataclass
class RigidPose:
    """Pose of a rigid marker set's frame F in the camera (X_C = R X_F + t)."""

    rvec: np.ndarray
    tvec: np.ndarray
    reproj_px: float
    ids: list[int]
    ambiguous: bool
    cov6: np.ndarray = field(default_factory=lambda: np.full((6, 6), np.nan))  # of (rvec, tvec)


@dataclass
class BodyPose:
    p_W: np.ndarray           # body origin in {W} (ENU) [m]
    R_WB: np.ndarray          # body -> world
    cov_ned: np.ndarray       # 6x6 of (x, y, z NED, roll, pitch, yaw FRD->NED)
    reproj_px: float
    ids: list[int]


def _to_frame(sol_rvec, sol_tvec, mm: MapMarker) -> tuple[np.ndarray, np.ndarray]:
    """T_CF = T_CM T_FM^-1 for one marker's solution."""
    R_CM, _ = cv2.Rodrigues(np.asarray(sol_rvec, float))
    R_FM, t_FM = transform(mm)
    R = R_CM @ R_FM.T
    t = np.asarray(sol_tvec, float) - R @ t_FM
    return cv2.Rodrigues(R)[0].ravel(), t


def _start(rvec: np.ndarray, tvec: np.ndarray, row: np.ndarray) -> np.ndarray:
    """One start of the fused refinement: a marker's pose in the camera and ``row``, where that
    marker sits in the set's frame (R_FM, t_FM; ``_IDENTITY_ROW`` for a pose of the frame itself)."""
    return np.concatenate((rvec.ravel(), tvec.ravel(), row))


def _consts(mm: MapMarker) -> tuple[np.ndarray, np.ndarray]:
    """(corners in the set's frame 4 x 3, (R_FM, t_FM) as 12 numbers) of a map marker, made once."""
    c = _CONSTS.get(id(mm))
    if c is None or c[0] is not mm:
        R, t = transform(mm)
        c = _CONSTS[id(mm)] = (mm, corners_in_parent(mm), np.concatenate((R.ravel(), t)))
    return c[1], c[2]


_IDENTITY_ROW = np.concatenate((np.eye(3).ravel(), np.zeros(3)))
_CONSTS: dict = {}


def solve_rigid(markers: list[Marker], mapped: dict[int, MapMarker], cam: CameraModel,
                ambiguity_ratio: float = 2.0, ambiguity_margin_px: float = 0.5,
                Kd: tuple[np.ndarray, np.ndarray] | None = None) -> RigidPose | None:
    """One pose for every marker of ``markers`` that ``mapped`` places in a common frame; ``Kd`` the
    camera's (K, distortion) arrays when the caller has them (else made from ``cam``). The
    refinement, the ambiguity between its minima and the covariance are compiled
    (csrc/ah_vis_pose.c, one call)."""
    use = [m for m in markers if m.id in mapped]
    if not use:
        return None
    K, d = Kd if Kd is not None else (cam.k_array(), np.ascontiguousarray(cam.dist_array().ravel()))
    consts = [_consts(mapped[m.id]) for m in use]
    obj = np.concatenate([c[0] for c in consts])
    img = np.concatenate([m.corners for m in use])   # float64 (MarkerDetector.solve_all)
    ids = [m.id for m in use]
    if len(use) == 1:
        m = use[0]
        starts = [_start(m.best.rvec, m.best.tvec, consts[0][1])]
    else:
        # starts: the most reliable marker's pose; when even it is ambiguous, both of its IPPE poses
        # (the flipped one is the other local minimum worth checking) and SQPnP's global solution
        k = min(range(len(use)), key=lambda j: (use[j].ambiguous, use[j].best.reproj_px))
        key, row = use[k], consts[k][1]
        starts = [_start(s.rvec, s.tvec, row) for s in ((key.best, key.alt) if key.ambiguous else (key.best,))
                  if s is not None]
        if key.ambiguous:
            ok, rv, tv = cv2.solvePnP(obj, img, K, d, flags=cv2.SOLVEPNP_SQPNP)
            if ok:
                starts.append(_start(rv, tv, _IDENTITY_ROW))
    r = _vis.rigid(obj, img, K, d, np.array(starts), len(use) > 1, ambiguity_ratio, ambiguity_margin_px,
                   SIGMA_FLOOR_PX)
    if r is None:
        return None  # no start ends with every corner in front of the camera
    rv, tv, err, amb, cov6 = r
    if len(use) == 1:  # the marker's own IPPE pose: its error and ambiguity stand
        err, amb = use[0].best.reproj_px, use[0].ambiguous
    return RigidPose(rv, tv, err, ids, amb, cov6)


_W = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # ENU <-> NED
_B = np.diag([1.0, -1.0, -1.0])                                        # FLU <-> FRD


def ned_pose(p_W: np.ndarray, R_WB: np.ndarray) -> np.ndarray:
    """MAVLink's pose of a body pose in ENU / FLU: (x, y, z) NED and the ZYX angles (roll, pitch,
    yaw) of FRD in NED (converted here, at the boundary)."""
    Rn = _W @ R_WB @ _B
    out = np.empty(6)
    out[:3] = _W @ p_W
    out[3] = math.atan2(Rn[2, 1], Rn[2, 2])
    out[4] = -math.asin(max(-1.0, min(1.0, Rn[2, 0])))
    out[5] = math.atan2(Rn[1, 0], Rn[0, 0])
    return out


def mavlink_jacobian(rvec: np.ndarray, tvec: np.ndarray, ext: Extrinsic) -> np.ndarray:
    """d(ned_pose of the body) / d(rvec, tvec of T_CW), 6 x 6, in closed form: Rodrigues' own
    derivative dR_CW/drvec through the chain of ``body_pose`` and ``ned_pose`` (csrc/ah_vis_pose.c)."""
    return _vis.body(np.asarray(rvec, float), np.asarray(tvec, float), np.zeros((6, 6)), ext.R_BC, ext.p_B)[3]


def body_pose(ground: RigidPose, ext: Extrinsic) -> BodyPose:
    """T_WB = T_WC T_CB and the covariance J cov6 J^T of its MAVLink pose (compiled, one call)."""
    p, R, cov, _ = _vis.body(ground.rvec, ground.tvec, ground.cov6, ext.R_BC, ext.p_B)
    return BodyPose(p, R, cov, ground.reproj_px, ground.ids)


_PRIOR_STACKS: dict = {}


def ground_priors(mmap: MarkerMap, R_WB: np.ndarray, ext: Extrinsic) -> dict[int, np.ndarray]:
    """Expected R (marker -> camera) of every ground marker for a vehicle attitude R_WB."""
    key = id(mmap)
    st = _PRIOR_STACKS.get(key)
    if st is None or st[0] is not mmap:
        ground = mmap.ground()
        # [R_WM_0 | R_WM_1 | ...] side by side, 3 x 3M: one 2-D product gives every R_CW R_WM
        side = np.hstack([transform(m)[0] for m in ground]) if ground else np.zeros((3, 0))
        st = _PRIOR_STACKS[key] = (mmap, [(m.id, slice(3 * k, 3 * k + 3)) for k, m in enumerate(ground)], side)
    R = (R_WB @ ext.R_BC).T @ st[2]
    return {i: R[:, s] for i, s in st[1]}


def pallet_in_world(pallet: RigidPose, body: BodyPose, ext: Extrinsic) -> tuple[np.ndarray, np.ndarray]:
    """(p_WP, R_WP) of the pallet frame: T_WP = T_WB T_BC T_CP."""
    R_CP = cv2.Rodrigues(pallet.rvec)[0]
    R_WC = body.R_WB @ ext.R_BC
    p_WC = body.p_W + body.R_WB @ ext.p_B
    return p_WC + R_WC @ pallet.tvec, R_WC @ R_CP


def cov_upper21(cov: np.ndarray) -> list[float]:
    """MAVLink's covariance field: the upper-right triangle of the 6x6, row-major (21 floats)."""
    return [float(cov[i, j]) for i in range(6) for j in range(i, 6)]
