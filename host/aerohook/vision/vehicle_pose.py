"""From detected markers to the vehicle: body pose in {W} and the pallet's pose.

Every marker of one rigid set (the ground markers in {W}, or the pallet's markers in the
pallet frame) in view is used at once: all their corners go into one PnP problem, refined
by Levenberg-Marquardt (``solvePnPRefineLM``) from the most reliable marker's pose, or, when
every marker is ambiguous, from both IPPE solutions of the best one and from SQPnP (Terzakis &
Lourakis, ECCV 2020); the lowest reprojection error wins, and another minimum with another
attitude that reprojects nearly as well makes the set ambiguous. Markers spread over the ground
are not ambiguous together even when each is alone; a single ambiguous marker gives no pose.

Chain (X_A = R_AB X_B + t_AB): T_CW from PnP, T_WC = T_CW^-1, T_WB = T_WC T_CB with the
camera->body extrinsic T_BC of the vehicle parameters ([camera] position_B, q_BC).

Covariance: first-order, sigma^2 (J^T J)^-1 with J the reprojection Jacobian of the six
pose parameters (``projectPoints``) and sigma the residual's standard deviation (floored),
so it grows with range and with the residuals; propagated to the MAVLink pose (NED
position, roll pitch yaw of FRD) by its closed-form Jacobian.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from .camera_model import CameraModel
from .detect import Marker, rotation_angle
from .marker_map import MapMarker, MarkerMap, corners_in_parent, transform

_LM = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 10, 1e-9)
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


def solve_rigid(markers: list[Marker], mapped: dict[int, MapMarker], cam: CameraModel,
                ambiguity_ratio: float = 2.0, ambiguity_margin_px: float = 0.5,
                Kd: tuple[np.ndarray, np.ndarray] | None = None) -> RigidPose | None:
    """One pose for every marker of ``markers`` that ``mapped`` places in a common frame; ``Kd`` the
    camera's (K, distortion) arrays when the caller has them (else made from ``cam``)."""
    use = [m for m in markers if m.id in mapped]
    if not use:
        return None
    K, d = Kd if Kd is not None else (cam.k_array(), cam.dist_array())
    obj = np.concatenate([corners_in_parent(mapped[m.id]) for m in use])
    img = np.concatenate([m.corners for m in use]).astype(np.float64)
    ids = [m.id for m in use]
    if len(use) == 1:
        m = use[0]
        rv, tv = _to_frame(m.best.rvec, m.best.tvec, mapped[m.id])
        pose = RigidPose(rv, tv, m.best.reproj_px, ids, m.ambiguous)
    else:
        # starts: the most reliable marker's pose; when even it is ambiguous, both of its IPPE poses
        # (the flipped one is the other local minimum worth checking) and SQPnP's global solution
        key = min(use, key=lambda m: (m.ambiguous, m.best.reproj_px))
        if not key.ambiguous:  # a trusted marker's pose is a start as good as any (and cheaper)
            starts = [_to_frame(key.best.rvec, key.best.tvec, mapped[key.id])]
        else:
            starts = [_to_frame(s.rvec, s.tvec, mapped[key.id]) for s in (key.best, key.alt) if s is not None]
            ok, rv, tv = cv2.solvePnP(obj, img, K, d, flags=cv2.SOLVEPNP_SQPNP)
            if ok:
                starts.append((rv.ravel(), tv.ravel()))
        cands = []
        for rv, tv in starts:
            rv, tv = rv.reshape(3, 1).copy(), tv.reshape(3, 1).copy()
            rv, tv = cv2.solvePnPRefineLM(obj, img, K, d, rv, tv, _LM)
            R = cv2.Rodrigues(rv)[0]
            if (obj @ R[2] + tv[2, 0]).min() <= 0:
                continue  # behind the camera
            uv, J = cv2.projectPoints(obj, rv, tv, K, d)
            res = uv.reshape(-1, 2) - img
            cands.append((math.sqrt(float(np.einsum("ij,ij->", res, res)) / len(res)), rv.ravel(), tv.ravel(), R,
                          res, J))
        if not cands:
            return None
        cands.sort(key=lambda c: c[0])
        e0, rv, tv, R0, res, J = cands[0]
        # another local minimum (a different attitude) that reprojects nearly as well: ambiguous
        amb = any(rotation_angle(R0, c[3]) > math.radians(5.0)
                  and c[0] <= ambiguity_ratio * e0 + ambiguity_margin_px for c in cands[1:])
        pose = RigidPose(rv, tv, e0, ids, amb)
        pose.cov6 = _covariance(res, J)
        return pose
    pose.cov6 = _pose_covariance(obj, img, pose.rvec, pose.tvec, K, d)
    return pose


def _pose_covariance(obj, img, rvec, tvec, K, d) -> np.ndarray:
    uv, J = cv2.projectPoints(obj, rvec, tvec, K, d)
    return _covariance(uv.reshape(-1, 2) - img, J)


def _covariance(res: np.ndarray, J: np.ndarray) -> np.ndarray:
    """sigma^2 (J^T J)^-1 of the residuals ``res`` (N x 2) and projectPoints' Jacobian ``J``."""
    r = res.ravel()
    J6 = J[:, :6]
    dof = max(r.size - 6, 2)
    sigma = max(math.sqrt(float(r @ r) / dof), SIGMA_FLOOR_PX)
    ok, inv = cv2.invert(J6.T @ J6, flags=cv2.DECOMP_LU)   # (np.linalg.inv: ~10x the call overhead)
    return sigma * sigma * inv if ok else np.full((6, 6), np.inf)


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


def _ext_consts(ext: Extrinsic) -> tuple[np.ndarray, np.ndarray]:
    """(R_BC^T B, R_BC^T p_B) of an extrinsic, cached on it: R_WB B = R_WC (R_BC^T B) and
    R_WB p_B = R_WC (R_BC^T p_B), so every frame needs only R_WC."""
    c = ext.__dict__.get("_consts")
    if c is None:
        c = ext.__dict__["_consts"] = (ext.R_BC.T @ _B, ext.R_BC.T @ ext.p_B)
    return c


def _jacobian(R_CW: np.ndarray, dR: np.ndarray, t: np.ndarray, ext: Extrinsic) -> tuple[np.ndarray, np.ndarray]:
    """(J, Rn): d(ned_pose of the body) / d(rvec, tvec of T_CW), 6 x 6, from R_CW and Rodrigues'
    3 x 9 derivative ``dR`` (dR_CW / drvec), and Rn = W R_WB B, the body's FRD attitude in NED."""
    Rbb, v = _ext_consts(ext)
    D = dR.reshape(3, 3, 3)                     # D[k] = dR_CW / drvec_k, so dR_WC / drvec_k = D[k]^T
    J = np.empty((6, 6))
    # p_W = -R_WC (t + R_BC^T p_B): d/drvec_k = -D[k]^T (t + v); d/dt = -R_WC
    J[:3, :3] = _W @ -(D.transpose(0, 2, 1) @ (t + v)).T
    J[:3, 3:] = -_W @ R_CW.T
    Rn = _W @ R_CW.T @ Rbb
    dRn = _W @ D.transpose(0, 2, 1) @ Rbb       # 3 x 3 x 3: dRn / drvec_k
    # roll = atan2(Rn21, Rn22), pitch = -asin(Rn20), yaw = atan2(Rn10, Rn00) (ned_pose)
    J[3, :3] = (Rn[2, 2] * dRn[:, 2, 1] - Rn[2, 1] * dRn[:, 2, 2]) / (Rn[2, 1] ** 2 + Rn[2, 2] ** 2)
    J[4, :3] = dRn[:, 2, 0] / -math.sqrt(max(1.0 - Rn[2, 0] ** 2, 1e-18))
    J[5, :3] = (Rn[0, 0] * dRn[:, 1, 0] - Rn[1, 0] * dRn[:, 0, 0]) / (Rn[0, 0] ** 2 + Rn[1, 0] ** 2)
    J[3:, 3:] = 0.0
    return J, Rn


def mavlink_jacobian(rvec: np.ndarray, tvec: np.ndarray, ext: Extrinsic) -> np.ndarray:
    """d(ned_pose of the body) / d(rvec, tvec of T_CW), 6 x 6, in closed form: Rodrigues' own
    derivative dR_CW/drvec through the chain of ``body_pose`` and ``ned_pose``."""
    R_CW, dR = cv2.Rodrigues(np.asarray(rvec, float))
    return _jacobian(R_CW, dR, np.asarray(tvec, float), ext)[0]


def body_pose(ground: RigidPose, ext: Extrinsic) -> BodyPose:
    R_CW, dR = cv2.Rodrigues(ground.rvec)
    R_WC = R_CW.T
    _, v = _ext_consts(ext)
    p = -R_WC @ (ground.tvec + v)               # p_WC - R_WB p_B, with the cached v = R_BC^T p_B
    J, _ = _jacobian(R_CW, dR, ground.tvec, ext)
    cov = J @ ground.cov6 @ J.T
    return BodyPose(p, R_WC @ ext.R_BC.T, 0.5 * (cov + cov.T), ground.reproj_px, ground.ids)


_PRIOR_STACKS: dict = {}


def ground_priors(mmap: MarkerMap, R_WB: np.ndarray, ext: Extrinsic) -> dict[int, np.ndarray]:
    """Expected R (marker -> camera) of every ground marker for a vehicle attitude R_WB."""
    key = id(mmap)
    st = _PRIOR_STACKS.get(key)
    if st is None or st[0] is not mmap:
        ground = mmap.ground()
        st = _PRIOR_STACKS[key] = (mmap, [m.id for m in ground],
                                   np.stack([transform(m)[0] for m in ground]) if ground else np.zeros((0, 3, 3)))
    R = (R_WB @ ext.R_BC).T @ st[2]             # R_CW R_WM for all of them at once
    return dict(zip(st[1], R))


def pallet_in_world(pallet: RigidPose, body: BodyPose, ext: Extrinsic) -> tuple[np.ndarray, np.ndarray]:
    """(p_WP, R_WP) of the pallet frame: T_WP = T_WB T_BC T_CP."""
    R_CP = cv2.Rodrigues(pallet.rvec)[0]
    R_WC = body.R_WB @ ext.R_BC
    p_WC = body.p_W + body.R_WB @ ext.p_B
    return p_WC + R_WC @ pallet.tvec, R_WC @ R_CP


def cov_upper21(cov: np.ndarray) -> list[float]:
    """MAVLink's covariance field: the upper-right triangle of the 6x6, row-major (21 floats)."""
    return [float(cov[i, j]) for i in range(6) for j in range(i, 6)]
