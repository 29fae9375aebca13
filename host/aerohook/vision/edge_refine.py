"""Corner refinement from the marker's four outer edges.

``cornerSubPix`` (OpenCV's sub-pixel refinement, made for chessboard X corners) is pulled
inwards on the L corner of a black square on white: the corners come out a few tenths of a
pixel inside, the marker looks smaller and its range too long (about 0.7 % at 1164x874).
Here every outer edge of the black border is located where the image crosses half-way
between the border's black and the quiet zone's white, at ``n`` points along its middle part
(bilinear samples along the edge normal, rounded to the grey level as ``cv2.remap`` gives them,
16 per edge over its middle 70 %); the points are undistorted (as ``cv2.undistortPoints``:
edges are straight lines only in the ideal pinhole image), a line is fitted to each edge
(total least squares) and the corners are the intersections of adjacent lines, distorted back
as ``cv2.projectPoints`` does. A marker whose edge fit fails is flagged; the detector then gives
it ``cornerSubPix`` corners instead.

It runs on every frame of the detection stream, so it is compiled (``aerohook.vision._vis``,
C99 in csrc/ah_vis_edges.c): one call per frame for all markers. The edge fit replaces ArUco's
own sub-pixel step, so the detector runs without it (``CORNER_REFINE_NONE``) and the fit
starts from its contour corners.
"""
from __future__ import annotations

import numpy as np

from . import _vis


def refine(gray: np.ndarray, corners: np.ndarray, K: np.ndarray, dist: np.ndarray, bits: int,
           n: int = 16, m: int = 25, max_move: float = 2.0, max_depth: float = 6.0) -> tuple[np.ndarray, np.ndarray]:
    """(refined corners M x 4 x 2, fit good M) of the markers ``corners`` (M x 4 x 2, OpenCV order,
    ``bits`` x ``bits`` data cells); a marker whose fit fails or moves a corner by more than
    ``max_move`` px keeps its corners, flagged not good. The profiles reach half a border cell
    each side of the starting edge, at most ``max_depth`` px; the ends of each edge's sampled
    part stay 0.9 cell of a 4x4 marker from the corners, farther than that depth, so no profile
    crosses the neighbouring edge."""
    return _vis.edge_fit(gray, np.ascontiguousarray(corners, np.float64).reshape(-1, 4, 2), K, dist, bits,
                         max_move, max_depth, n, m)
