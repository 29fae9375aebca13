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


@lru_cache(maxsize=8)
def _pattern(n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """(positions along an edge in [0.15, 0.85], n; unit offsets along its normal, outside -> inside, m).
    The ends stay 0.9 cell of a 4x4 marker from the corners, farther than the half-cell sampling
    depth: no profile crosses the neighbouring edge."""
    return np.linspace(0.15, 0.85, n), np.linspace(-1.0, 1.0, m)


def refine(gray: np.ndarray, corners: np.ndarray, K: np.ndarray, dist: np.ndarray, bits: int,
           n: int = 16, m: int = 25, max_move: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """(refined corners M x 4 x 2, fit good M) of the markers ``corners`` (M x 4 x 2, OpenCV order,
    ``bits`` x ``bits`` data cells); a marker whose fit fails or moves a corner by more than
    ``max_move`` px keeps its corners, flagged not good."""
    c = np.asarray(corners, np.float64).reshape(-1, 4, 2)
    M = len(c)
    if M == 0:
        return c, np.zeros(0, bool)
    ts, unit = _pattern(n, m)
    ab = c[:, _NEXT] - c                                       # M x 4 x 2, corner i -> i + 1
    length = np.sqrt(np.einsum("mek,mek->me", ab, ab))         # M x 4
    d = ab / np.maximum(length, 1e-9)[..., None]
    inward = np.empty_like(d)
    inward[..., 0], inward[..., 1] = -d[..., 1], d[..., 0]
    flip = np.einsum("mek,mek->me", inward, c.mean(1, keepdims=True) - c) < 0
    inward[flip] *= -1.0
    depth = np.clip(length.sum(1) * (0.125 / (bits + 2)), 1.0, 6.0)   # half a border cell each way, M
    offs = unit[None, :] * depth[:, None]                       # M x m [px]
    base = c[:, :, None, :] + ts[None, None, :, None] * ab[:, :, None, :]        # M x 4 x n x 2
    step = inward[:, :, None, None, :] * offs[:, None, None, :, None]            # M x 4 x 1 x m x 2
    rows = M * 4 * n
    pts = (base[:, :, :, None, :] + step).astype(np.float32).reshape(rows, m, 2)
    prof = cv2.remap(gray, pts, None, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE).astype(np.float64)
    inside, outside = prof[:, -3:].sum(1) * (1.0 / 3.0), prof[:, :3].sum(1) * (1.0 / 3.0)
    mid = 0.5 * (inside + outside)
    below = prof <= mid[:, None]
    j = np.argmax(below, axis=1)                # first sample (from outside) at or under the mid level
    ok = (outside - inside > 20.0) & (j > 0)    # j > 0 also means some sample is below the mid level
    j = np.maximum(j, 1)
    r = np.arange(rows)
    p0, p1 = prof[r, j - 1], prof[r, j]
    f = (p0 - mid) / np.maximum(p0 - p1, 1e-9)
    # the crossing's offset along the normal, in px: the offsets are evenly spaced
    o = (unit[j - 1] + f * (unit[1] - unit[0])) * np.repeat(depth, 4 * n)
    edge_pts = base.reshape(rows, 2) + o[:, None] * np.repeat(inward.reshape(M * 4, 2), n, axis=0)
    und = cv2.undistortPoints(edge_pts.reshape(-1, 1, 2), K, dist).reshape(M * 4, n, 2)
    okm = ok.reshape(M * 4, n)
    # total least squares per edge, closed form: the line runs along the principal axis of the
    # points' 2x2 scatter, angle 0.5 atan2(2 s_xy, s_xx - s_yy)
    wgt = okm.astype(np.float64)
    cnt = wgt.sum(1)
    ctr = np.einsum("en,enk->ek", wgt, und) / np.maximum(cnt, 1.0)[:, None]
    dq = (und - ctr[:, None, :]) * wgt[..., None]
    sxx = np.einsum("en,en->e", dq[..., 0], dq[..., 0])
    syy = np.einsum("en,en->e", dq[..., 1], dq[..., 1])
    sxy = np.einsum("en,en->e", dq[..., 0], dq[..., 1])
    ang = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    nx, ny = -np.sin(ang), np.cos(ang)                # each edge's line: nx x + ny y = nx cx + ny cy
    rhs = nx * ctr[:, 0] + ny * ctr[:, 1]
    nx, ny, rhs = nx.reshape(M, 4), ny.reshape(M, 4), rhs.reshape(M, 4)
    # corner i: edge i - 1 and edge i meet (Cramer's rule)
    ax, ay, ar = nx[:, _PREV], ny[:, _PREV], rhs[:, _PREV]
    det = ax * ny - ay * nx
    okd = np.abs(det) > 1e-12
    det = np.where(okd, det, 1.0)
    obj = np.ones((M * 4, 3))
    obj[:, 0] = ((ar * ny - ay * rhs) / det).ravel()
    obj[:, 1] = ((ax * rhs - ar * nx) / det).ravel()
    good = (cnt.reshape(M, 4) >= max(3, n // 3)).all(1) & okd.all(1) & (length >= 4.0).all(1)
    uv, _ = cv2.projectPoints(obj, _ZERO3, _ZERO3, K, dist)
    uv = uv.reshape(M, 4, 2)
    # a fit that moves a corner by more than max_move (2 px from ArUco's corners) is not trusted
    dd = uv - c
    good &= np.einsum("mck,mck->mc", dd, dd).max(1) <= max_move * max_move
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
