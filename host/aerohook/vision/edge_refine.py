"""Corner refinement from the marker's four outer edges.

``cornerSubPix`` (OpenCV's sub-pixel refinement, made for chessboard X corners) is pulled
inwards on the L corner of a black square on white: the corners come out a few tenths of a
pixel inside, the marker looks smaller and its range too long (about 0.7 % at 1164x874).
Here every outer edge of the black border is located where the image crosses half-way
between the border's black and the quiet zone's white, at ``n`` points along its middle part
(bilinear samples along the edge normal); the points are undistorted (``undistortPoints``:
edges are straight lines only in the ideal pinhole image), a line is fitted to each edge
(total least squares) and the corners are the intersections of adjacent lines, distorted back
with ``projectPoints``. A corner whose edge fit fails keeps its ArUco position.
"""
from __future__ import annotations

import cv2
import numpy as np


def refine_all(gray: np.ndarray, corners: list, K: np.ndarray, dist: np.ndarray, bits: int,
               n: int = 12, m: int = 25) -> list[np.ndarray]:
    """Refined 4 x 2 corners (OpenCV order) of every marker of a frame (``bits`` x ``bits`` data
    cells), all edges in one vectorised pass; a marker whose fit fails keeps its corners."""
    if not len(corners):
        return []
    c = np.stack([np.asarray(x, np.float64).reshape(4, 2) for x in corners])    # M x 4 x 2
    M = len(c)
    a, b = c, np.roll(c, -1, axis=1)           # edge i runs from corner i to corner i + 1
    length = np.linalg.norm(b - a, axis=2)     # M x 4
    d = (b - a) / np.maximum(length, 1e-9)[..., None]
    inward = np.stack([-d[..., 1], d[..., 0]], -1)
    flip = np.sum(inward * (c.mean(1, keepdims=True) - a), axis=2) < 0
    inward[flip] *= -1.0
    depth = np.clip(0.5 * length.mean(1) / (bits + 2), 1.0, 6.0)   # half a border cell each way, M
    ts = np.linspace(0.2, 0.8, n)
    offs = np.linspace(-1.0, 1.0, m)[None, :] * depth[:, None]      # M x m, outside -> inside
    base = a[:, :, None, :] + ts[None, None, :, None] * (b - a)[:, :, None, :]          # M x 4 x n x 2
    pts = base[:, :, :, None, :] + offs[:, None, None, :, None] * inward[:, :, None, None, :]
    rows = M * 4 * n
    prof = cv2.remap(gray, pts[..., 0].reshape(rows, m).astype(np.float32),
                     pts[..., 1].reshape(rows, m).astype(np.float32), cv2.INTER_LINEAR,
                     borderMode=cv2.BORDER_REPLICATE).astype(np.float64)
    inside, outside = prof[:, -3:].mean(1), prof[:, :3].mean(1)
    mid = 0.5 * (inside + outside)
    below = prof <= mid[:, None]
    j = np.argmax(below, axis=1)                # first sample (from outside) at or under the mid level
    ok = (outside - inside > 20.0) & below.any(1) & (j > 0)
    j = np.maximum(j, 1)
    r = np.arange(rows)
    p0, p1 = prof[r, j - 1], prof[r, j]
    f = (p0 - mid) / np.maximum(p0 - p1, 1e-9)
    orow = np.repeat(offs, 4 * n, axis=0)       # each row's offsets
    o = orow[r, j - 1] + f * (orow[r, j] - orow[r, j - 1])
    edge_pts = base.reshape(rows, 2) + o[:, None] * np.repeat(inward.reshape(M * 4, 2), n, axis=0)
    und = cv2.undistortPoints(edge_pts.reshape(-1, 1, 2), K, dist).reshape(M * 4, n, 2)
    okm = ok.reshape(M * 4, n)
    # total least squares per edge, closed form: the line runs along the principal axis of the
    # points' 2x2 scatter, angle 0.5 atan2(2 s_xy, s_xx - s_yy)
    wgt = okm.astype(np.float64)
    cnt = np.maximum(wgt.sum(1), 1.0)
    ctr = (und * wgt[..., None]).sum(1) / cnt[:, None]
    dq = (und - ctr[:, None, :]) * wgt[..., None]
    sxx, syy, sxy = (dq[..., 0] ** 2).sum(1), (dq[..., 1] ** 2).sum(1), (dq[..., 0] * dq[..., 1]).sum(1)
    ang = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    nrm = np.stack([-np.sin(ang), np.cos(ang)], 1)
    lines = np.column_stack([nrm, -np.sum(nrm * ctr, axis=1)]).reshape(M, 4, 3)
    # corner i is where edge i-1 (into it) meets edge i (out of it)
    pc = np.cross(np.roll(lines, 1, axis=1), lines)                 # M x 4 x 3
    good = (okm.reshape(M, 4, n).sum(2) >= max(3, n // 3)).all(1) & (np.abs(pc[..., 2]) > 1e-12).all(1) \
        & (length >= 4.0).all(1)
    xy = pc[..., :2] / np.where(np.abs(pc[..., 2:]) > 1e-12, pc[..., 2:], 1.0)
    obj = np.concatenate([xy.reshape(-1, 2), np.ones((M * 4, 1))], 1)
    uv, _ = cv2.projectPoints(obj, np.zeros(3), np.zeros(3), K, dist)
    uv = uv.reshape(M, 4, 2)
    # a fit that moves a corner by more than 2 px is not trusted
    good &= np.max(np.linalg.norm(uv - c, axis=2), axis=1) <= 2.0
    return [uv[k] if good[k] else c[k] for k in range(M)]
