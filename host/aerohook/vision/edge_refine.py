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


def _edge_points(gray: np.ndarray, a: np.ndarray, b: np.ndarray, inward: np.ndarray, depth: float,
                 n: int) -> np.ndarray | None:
    """Sub-pixel points of the edge a -> b (``inward`` the unit normal into the marker)."""
    ts = np.linspace(0.2, 0.8, n)
    base = a[None, :] + ts[:, None] * (b - a)[None, :]
    offs = np.linspace(-depth, depth, 2 * int(np.ceil(depth * 4)) + 1)   # quarter-pixel steps
    pts = base[:, None, :] + offs[None, :, None] * inward[None, None, :]
    prof = cv2.remap(gray, pts[..., 0].astype(np.float32), pts[..., 1].astype(np.float32), cv2.INTER_LINEAR,
                     borderMode=cv2.BORDER_REPLICATE).astype(np.float64)   # n x m, inside at +offs
    inside, outside = prof[:, -3:].mean(1), prof[:, :3].mean(1)
    good = outside - inside > 20.0   # contrast: white quiet zone outside, black border inside
    out = []
    for k in np.nonzero(good)[0]:
        mid = 0.5 * (inside[k] + outside[k])
        p = prof[k]
        below = np.nonzero(p <= mid)[0]
        if not len(below) or below[0] == 0:
            continue
        j = below[0]  # first sample (from outside) at or under the mid level
        f = (p[j - 1] - mid) / max(p[j - 1] - p[j], 1e-9)
        o = offs[j - 1] + f * (offs[j] - offs[j - 1])
        out.append(base[k] + o * inward)
    return np.array(out) if len(out) >= max(3, n // 3) else None


def _fit_line(p: np.ndarray) -> np.ndarray:
    """(a, b, c) with a x + b y + c = 0, |(a, b)| = 1, total least squares."""
    c = p.mean(0)
    _, _, vt = np.linalg.svd(p - c)
    nrm = vt[1]
    return np.array([nrm[0], nrm[1], -nrm @ c])


def refine(gray: np.ndarray, corners: np.ndarray, K: np.ndarray, dist: np.ndarray, bits: int,
           n: int = 12) -> np.ndarray:
    """Refined 4 x 2 corners (OpenCV order) of one marker with ``bits`` x ``bits`` data cells."""
    c = np.asarray(corners, np.float64).reshape(4, 2)
    side = np.mean(np.linalg.norm(c - np.roll(c, -1, axis=0), axis=1))
    depth = float(np.clip(0.5 * side / (bits + 2), 1.0, 6.0))  # half a border cell each way
    centre = c.mean(0)
    lines = []
    for i in range(4):
        a, b = c[i], c[(i + 1) % 4]
        d = (b - a) / max(np.linalg.norm(b - a), 1e-9)
        inward = np.array([-d[1], d[0]])
        if inward @ (centre - a) < 0:
            inward = -inward
        pts = _edge_points(gray, a, b, inward, depth, n)
        if pts is None:
            return c
        und = cv2.undistortPoints(pts.reshape(-1, 1, 2), K, dist).reshape(-1, 2)
        lines.append(_fit_line(und))
    out = np.empty((4, 3))
    for i in range(4):  # corner i is where edge i-1 (into it) meets edge i (out of it)
        p = np.cross(lines[i - 1], lines[i])
        if abs(p[2]) < 1e-12:
            return c
        out[i] = [p[0] / p[2], p[1] / p[2], 1.0]
    uv, _ = cv2.projectPoints(out, np.zeros(3), np.zeros(3), K, dist)
    uv = uv.reshape(4, 2)
    if np.max(np.linalg.norm(uv - c, axis=1)) > 2.0:  # a fit that moves a corner this far is not trusted
        return c
    return uv
