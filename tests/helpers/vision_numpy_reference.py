"""The numpy implementation of the vision pipeline's per-frame numerics (edge fit, IPPE pose
choice, fused multi-marker refinement with OpenCV's solvePnPRefineLM, covariance from
projectPoints' Jacobian, body pose), as it was before the compiled aerohook.vision._vis replaced
it: the reference the compiled code is checked against (tests/host/vision/test_native_vs_numpy.py).
Built from numpy and OpenCV calls only, so it shares no code with the C it checks."""
from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np

from aerohook.vision.camera_model import CameraModel
from aerohook.vision.detect import Marker, Solution, rotation_angle, square_points
from aerohook.vision.marker_map import MapMarker, corners_in_parent
from aerohook.vision.vehicle_pose import SIGMA_FLOOR_PX, BodyPose, Extrinsic, RigidPose, _B, _to_frame, _W

_LM = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 10, 1e-9)
_SQRT2 = math.sqrt(2.0)

_NEXT = np.array([1, 2, 3, 0])   # edge i runs from corner i to corner i + 1
_PREV = np.array([3, 0, 1, 2])   # corner i is where edge i - 1 (into it) meets edge i (out of it)
_ZERO3 = np.zeros(3)
_CROSS = np.array([1.0, -1.0])   # (ab_y, -ab_x) . c = the cross product c x ab
_LEFT = np.array([-1.0, 1.0])    # (-ab_y, ab_x): the normal to the left of ab


@lru_cache(maxsize=8)
def _pattern(n: int, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The sampling pattern, built once per (n, m): positions along an edge in [0.15, 0.85] (n) and
    unit offsets along its normal, outside -> inside (m); Q, n*m x 3 rows (1, t, u) that map an
    edge's (start, direction, normal step) to its sample points in one matrix product; W, m x 2,
    the means of the first and the last three samples of a profile. The ends stay 0.9 cell of a
    4x4 marker from the corners, farther than the half-cell sampling depth: no profile crosses
    the neighbouring edge."""
    ts, unit = np.linspace(0.15, 0.85, n), np.linspace(-1.0, 1.0, m)
    Q = np.stack([np.ones(n * m), np.repeat(ts, m), np.tile(unit, n)], 1).astype(np.float32)
    W = np.zeros((m, 2), np.float32)
    W[:3, 0] = W[-3:, 1] = 1.0 / 3.0
    return ts, unit, Q, W


@lru_cache(maxsize=8)
def _row_starts(rows: int, m: int) -> np.ndarray:
    """Flat index of each profile's first sample (read-only, shared)."""
    r = np.arange(rows) * m
    r.flags.writeable = False
    return r


def edge_fit(gray: np.ndarray, corners: np.ndarray, K: np.ndarray, dist: np.ndarray, bits: int,
           n: int = 16, m: int = 25, max_move: float = 2.0, max_depth: float = 6.0) -> tuple[np.ndarray, np.ndarray]:
    """(refined corners M x 4 x 2, fit good M) of the markers ``corners`` (M x 4 x 2, OpenCV order,
    ``bits`` x ``bits`` data cells); a marker whose fit fails or moves a corner by more than
    ``max_move`` px keeps its corners, flagged not good. The profiles reach half a border cell
    each side of the starting edge, at most ``max_depth`` px (the finer their sampling)."""
    c = np.asarray(corners, np.float64).reshape(-1, 4, 2)
    M = len(c)
    if M == 0:
        return c, np.zeros(0, bool)
    E4 = M * 4
    ts, unit, Q, W = _pattern(n, m)
    # per edge: its start c_i, its run ab (to corner i + 1) and its inward normal step (half a
    # border cell long): sample (t, u) = c_i + t ab + u step
    E = np.empty((M, 4, 3, 2))
    E[:, :, 0] = c
    ab = E[:, :, 1]
    np.subtract(c[:, _NEXT], c, out=ab)
    length = np.hypot(ab[..., 0], ab[..., 1])                      # M x 4
    # the side the marker lies on: twice its signed area's sign (the same for every edge of a
    # convex outline); the normal to the left of ab, (-ab_y, ab_x), points inwards when positive
    area2 = np.einsum("mek,mek->m", c, ab[..., ::-1] * _CROSS)
    # half a border cell each way, M (np.minimum / np.maximum: np.clip's dispatch costs more than the work)
    depth = np.minimum(np.maximum(length.sum(1) * (0.125 / (bits + 2)), 1.0), max_depth)
    scale = (np.copysign(depth, area2)[:, None] / np.maximum(length, 1e-9))[..., None]
    np.multiply(ab[..., ::-1], scale * _LEFT, out=E[:, :, 2])
    E = E.reshape(E4, 3, 2)
    pts = np.matmul(Q, E.astype(np.float32)).reshape(1, E4 * n * m, 2)   # one row: remap's fastest layout
    prof = cv2.remap(gray, pts, None, cv2.INTER_LINEAR,
                     borderMode=cv2.BORDER_REPLICATE).reshape(E4 * n, m).astype(np.float32)
    io = prof @ W                                                   # rows x (outside, inside)
    mid = io.sum(1) * 0.5
    j = np.argmax(prof <= mid[:, None], axis=1)   # first sample (from outside) at or under the mid level
    ok = (io[:, 0] - io[:, 1] > 20.0) & (j > 0)   # j > 0 also means some sample is below the mid level
    jj = np.maximum(j, 1)
    flat = _row_starts(E4 * n, m) + jj
    pv = prof.ravel()
    p0, p1 = pv[flat - 1], pv[flat]
    # the crossing's offset along the normal in units of the step: the offsets are evenly spaced
    coef = np.empty((E4, n, 3))
    coef[..., 0], coef[..., 1] = 1.0, ts
    coef[..., 2] = (unit[0] + (jj - 1 + (p0 - mid) / np.maximum(p0 - p1, 1e-9)) * (unit[1] - unit[0])).reshape(E4, n)
    edge_pts = np.matmul(coef, E)                                   # E4 x n x 2
    und = cv2.undistortPoints(edge_pts.reshape(-1, 1, 2), K, dist).reshape(E4, n, 2)
    # total least squares per edge, closed form: the line runs along the principal axis of the
    # points' 2x2 scatter, angle 0.5 atan2(2 s_xy, s_xx - s_yy)
    wgt = ok.reshape(E4, n).astype(np.float64)
    cnt = wgt.sum(1)
    ctr = np.einsum("en,enk->ek", wgt, und) / np.maximum(cnt, 1.0)[:, None]
    dq = und - ctr[:, None, :]
    S = np.einsum("en,enk,enl->ekl", wgt, dq, dq)                   # E4 x 2 x 2
    ang = 0.5 * np.arctan2(2.0 * S[:, 0, 1], S[:, 0, 0] - S[:, 1, 1])
    nrm = np.empty((M, 4, 2))
    nrm[..., 0], nrm[..., 1] = -np.sin(ang).reshape(M, 4), np.cos(ang).reshape(M, 4)
    rhs = np.einsum("mek,mek->me", nrm, ctr.reshape(M, 4, 2))       # each edge's line: n . x = rhs
    # corner i: edge i - 1 and edge i meet (Cramer's rule)
    a, ar = nrm[:, _PREV], rhs[:, _PREV]
    det = a[..., 0] * nrm[..., 1] - a[..., 1] * nrm[..., 0]
    okd = np.abs(det) > 1e-12
    det[~okd] = 1.0
    obj = np.ones((E4, 3))
    obj[:, 0] = ((ar * nrm[..., 1] - a[..., 1] * rhs) / det).ravel()
    obj[:, 1] = ((a[..., 0] * rhs - ar * nrm[..., 0]) / det).ravel()
    uv, _ = cv2.projectPoints(obj, _ZERO3, _ZERO3, K, dist)
    uv = uv.reshape(M, 4, 2)
    # a fit that moves a corner by more than max_move (2 px from ArUco's corners) is not trusted
    dd = uv - c
    good = ((cnt.reshape(M, 4) >= max(3, n // 3)) & okd & (length >= 4.0)).all(1) & \
        (np.einsum("mck,mck->mc", dd, dd).max(1) <= max_move * max_move)
    return np.where(good[:, None, None], uv, c), good


def solve(self, marker_id: int, corners: np.ndarray, prior_R: np.ndarray | None = None,
          prior_tol: float | None = None) -> tuple[Marker, bool]:
    """The pose of one detected marker of the MarkerDetector ``self`` and whether it passes the
    reprojection check; ``prior_tol`` [rad] how far the prior may be off (default: the detector's)."""
    tol = self.prior_tol if prior_tol is None else prior_tol
    size = self.sizes.get(int(marker_id), self.marker_size)
    obj = square_points(size)
    img = np.asarray(corners, np.float64).reshape(4, 2)
    n, rvecs, tvecs, errs = cv2.solvePnPGeneric(obj, img, *self.arrays, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    # OpenCV's reprojectionError is the RMS over the 2N coordinates; x sqrt(2) = RMS corner distance
    errs = errs.ravel()
    sols = [Solution(rvecs[k].ravel(), tvecs[k].ravel(), float(errs[k]) * _SQRT2) for k in range(n)
            if tvecs[k][2, 0] > 0]  # in front of the camera
    sols.sort(key=lambda s: s.reproj_px)
    if not sols:
        dummy = Solution(np.zeros(3), np.zeros(3), float("inf"))
        return Marker(int(marker_id), size, img, dummy, None, True), False
    best, alt = sols[0], (sols[1] if len(sols) > 1 else None)
    ambiguous = alt is not None and \
        alt.reproj_px <= self.ambiguity_ratio * best.reproj_px + self.ambiguity_margin_px
    by_prior = False
    if prior_R is not None and alt is not None:
        a_best = rotation_angle(prior_R, cv2.Rodrigues(best.rvec)[0])
        a_alt = rotation_angle(prior_R, cv2.Rodrigues(alt.rvec)[0])
        if ambiguous:
            near, far = (best, alt) if a_best <= a_alt else (alt, best)
            a_near, a_far = min(a_best, a_alt), max(a_best, a_alt)
            # the prior decides only when it is close to one and clearly away from the other
            if a_near < tol and a_far > a_near + tol:
                best, alt, ambiguous, by_prior = near, far, False, True
            # nearly frontal: the two poses are a few degrees apart and both near the prior,
            # so either is harmless; the nearer one is taken
            elif a_far < tol and rotation_angle(cv2.Rodrigues(near.rvec)[0],
                                                            cv2.Rodrigues(far.rvec)[0]) < self.harmless:
                best, alt, ambiguous, by_prior = near, far, False, True
        elif a_best > 3 * tol and a_alt < tol:
            ambiguous = True  # the image and the prior disagree: trust neither
    ok = best.reproj_px <= self.max_reproj_px
    return Marker(int(marker_id), size, img, best, alt, ambiguous, by_prior), ok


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


def _ext_consts(ext: Extrinsic) -> tuple[np.ndarray, np.ndarray]:
    """(R_BC^T B, R_BC^T p_B) of an extrinsic, cached on it: R_WB B = R_WC (R_BC^T B) and
    R_WB p_B = R_WC (R_BC^T p_B), so every frame needs only R_WC."""
    c = ext.__dict__.get("_ref_consts")
    if c is None:
        c = ext.__dict__["_ref_consts"] = (ext.R_BC.T @ _B, ext.R_BC.T @ ext.p_B)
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
