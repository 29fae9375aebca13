"""Corner refinement from the marker's four outer edges.

``cornerSubPix`` (OpenCV's sub-pixel refinement, made for chessboard X corners) is pulled
inwards on the L corner of a black square on white: the corners come out a few tenths of a
pixel inside, the marker looks smaller and its range too long (about 0.7 % at 1164x874).
Here every outer edge of the black border is located where the image crosses half-way
between the border's black and the quiet zone's white, at ``n`` points along its middle part
(bilinear samples along the edge normal, 16 per edge over its middle 70 %); the points are undistorted (``undistortPoints``:
edges are straight lines only in the ideal pinhole image), a line is fitted to each edge
(total least squares) and the corners are the intersections of adjacent lines, distorted back
with ``projectPoints``. A marker whose edge fit fails is flagged; the detector then gives it
``cornerSubPix`` corners instead.

It runs on every frame of the detection stream, so it is written as one vectorised pass over
all edges of all markers (a few dozen numpy operations whatever the number of markers, the
sample pattern built once per (n, m)); the edge fit replaces ArUco's own sub-pixel step, so
the detector runs without it (``CORNER_REFINE_NONE``) and the fit starts from its contour
corners.
"""
from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np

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


def refine(gray: np.ndarray, corners: np.ndarray, K: np.ndarray, dist: np.ndarray, bits: int,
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


def refine_all(gray: np.ndarray, corners: list, K: np.ndarray, dist: np.ndarray, bits: int,
               n: int = 16, m: int = 25) -> list[np.ndarray]:
    """Refined 4 x 2 corners (OpenCV order) of every marker of a frame, as a list; a marker whose
    fit fails keeps its corners."""
    if not len(corners):
        return []
    out, _ = refine(gray, np.concatenate([np.asarray(x, np.float64).reshape(1, 4, 2) for x in corners]), K, dist,
                    bits, n, m)
    return list(out)
