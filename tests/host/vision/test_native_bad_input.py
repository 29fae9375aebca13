"""Bad input to the compiled vision numerics (aerohook.vision._vis) is a clear one-line
TypeError / ValueError naming the argument, never a crash or a silent wrong answer; empty
frames (no marker) give empty results."""
from __future__ import annotations

import numpy as np
import pytest

from aerohook.vision import _vis, camera_model, detect
from aerohook.vision.dictionaries import VisionError

CAM = camera_model.thesis_camera(1164, 874)
K, D = CAM.k_array(), np.ascontiguousarray(CAM.dist_array().ravel())
GRAY = np.full((100, 120), 200, np.uint8)
CORNERS = np.array([[[30.0, 30.0], [70.0, 30.0], [70.0, 70.0], [30.0, 70.0]]])


def _poses(corners=CORNERS, sizes=None, priors=None, has=None, k=K, d=D):
    M = len(corners)
    return _vis.marker_poses(corners, np.full(M, 0.1) if sizes is None else sizes, k, d,
                             np.zeros((M, 3, 3)) if priors is None else priors,
                             np.zeros(M, bool) if has is None else has, 0.2, 2.0, 0.5, 0.07, 1.5)


def test_no_marker_gives_empty_results():
    out, good = _vis.edge_fit(GRAY, np.zeros((0, 4, 2)), K, D, 4)
    assert out.shape == (0, 4, 2) and good.shape == (0,)
    sols, flags = _poses(np.zeros((0, 4, 2)))
    assert sols.shape == (0, 2, 7) and flags.shape == (0, 4)


@pytest.mark.parametrize("bad, what", [
    (lambda: _vis.edge_fit(GRAY, CORNERS.astype(np.float32), K, D, 4), "corners: expected a numpy float64"),
    (lambda: _vis.edge_fit(GRAY, CORNERS.tolist(), K, D, 4), "corners: expected a numpy float64"),
    (lambda: _vis.edge_fit(GRAY, CORNERS.reshape(1, 8), K, D, 4), "corners: expected shape (M, 4, 2)"),
    (lambda: _vis.edge_fit(GRAY, CORNERS[:, :3], K, D, 4), "corners: expected shape (M, 4, 2)"),
    (lambda: _vis.edge_fit(GRAY.astype(float), CORNERS, K, D, 4), "gray: expected a numpy uint8"),
    (lambda: _vis.edge_fit(np.zeros((0, 5), np.uint8), CORNERS, K, D, 4), "gray: empty image"),
    (lambda: _vis.edge_fit(GRAY[:, ::2], CORNERS, K, D, 4), "gray: rows must be contiguous"),
    (lambda: _vis.edge_fit(GRAY, CORNERS, K, D, 4, n=200), "edge_fit: needs"),
    (lambda: _vis.edge_fit(GRAY, CORNERS, K, D, 4, max_depth=float("nan")), "max_depth"),
    (lambda: _vis.edge_fit(GRAY, CORNERS, K[:2], D, 4), "K: expected shape (3, 3)"),
    (lambda: _vis.edge_fit(GRAY, CORNERS, K, D[:3], 4), "dist: expected 4, 5, 8, 12 or 14"),
    (lambda: _vis.edge_fit(GRAY, CORNERS, K, np.r_[D, np.zeros(7), 0.01, 0.0], 4), "tilted-sensor"),
    (lambda: _vis.edge_fit(GRAY, CORNERS, np.diag([0.0, 1.0, 1.0]), D, 4), "fx and fy must be > 0"),
    (lambda: _poses(sizes=np.array([-0.1])), "sizes: marker 0 has side -0.1"),
    (lambda: _poses(sizes=np.array([0.1, 0.1])), "sizes: expected shape (M,)"),
    (lambda: _poses(has=np.ones(1, np.uint8)), "has_prior: expected a numpy bool"),
    (lambda: _poses(priors=np.full((1, 3, 3), np.nan), has=np.ones(1, bool)), "priors: not finite"),
    (lambda: _vis.ippe_square(CORNERS[0], 0.0, K, D), "size: 0"),
    (lambda: _vis.rigid(np.zeros((2, 3)), np.zeros((2, 2)), K, D, np.zeros((1, 18)), True, 2.0, 0.5, 0.3),
     "obj: needs 3 to"),
    (lambda: _vis.rigid(np.zeros((4, 3)), np.zeros((3, 2)), K, D, np.zeros((1, 18)), True, 2.0, 0.5, 0.3),
     "img: expected shape (N, 2)"),
    (lambda: _vis.rigid(np.zeros((4, 3)), np.zeros((4, 2)), K, D, np.zeros((0, 18)), True, 2.0, 0.5, 0.3),
     "starts: needs 1 to"),
    (lambda: _vis.body(np.zeros(3), np.zeros(3), np.eye(6), np.eye(3), np.zeros(2)), "p_B: expected shape (3,)"),
    (lambda: _vis.body(np.full(3, np.inf), np.zeros(3), np.eye(6), np.eye(3), np.zeros(3)), "rvec: not finite"),
])
def test_bad_input_is_a_clear_error(bad, what):
    with pytest.raises((TypeError, ValueError)) as e:
        bad()
    assert what in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("where", [(0, 0, 0), (0, 2, 1)])
def test_nan_or_infinite_corners_are_refused(where):
    for v in (np.nan, np.inf):
        c = CORNERS.copy()
        c[where] = v
        with pytest.raises(ValueError, match="corners: not finite"):
            _vis.edge_fit(GRAY, c, K, D, 4)
        with pytest.raises(ValueError, match="corners: not finite"):
            _poses(c)
        with pytest.raises(ValueError, match="corners: not finite"):
            _vis.ippe_square(np.ascontiguousarray(c[0]), 0.1, K, D)
        obj = np.c_[np.arange(4.0), np.zeros(4), np.zeros(4)]
        with pytest.raises(ValueError, match="img: not finite"):
            _vis.rigid(obj, np.ascontiguousarray(c[0]), K, D, np.zeros((1, 18)), True, 2.0, 0.5, 0.3)


def test_a_degenerate_outline_gives_no_pose_not_a_crash():
    line = np.full((4, 2), 10.0)   # all four corners at one point (cv2.solvePnPGeneric: no solution either)
    assert _vis.ippe_square(line, 0.1, K, D) is None
    sols, flags = _poses(line[None])
    assert flags[0].tolist() == [0, 1, 0, 0] and np.isinf(sols[0, 0, 6])   # no pose, ambiguous, rejected
    # and the edge fit of a marker not in the image at all keeps its corners, flagged
    out, good = _vis.edge_fit(GRAY, CORNERS + 5000.0, K, D, 4)
    assert not good[0] and np.array_equal(out, CORNERS + 5000.0)


def test_a_tilted_sensor_camera_is_a_one_line_vision_error():
    cam = camera_model.CameraModel(CAM.K, list(CAM.dist) + [0.0] * 7 + [0.01, 0.0], CAM.width, CAM.height)
    with pytest.raises(VisionError, match="tilted-sensor"):
        detect.MarkerDetector(cam)
