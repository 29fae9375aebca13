"""The tracker's periodic discovery search (ArUco's multi-scale mode over the whole frame) finds a
marker that enters the view while the others are tracked by their edges, without a
full-resolution search; the bench counts the markers in view from the true poses."""
from __future__ import annotations

import math

import numpy as np

from aerohook.vision import bench, camera_model, detect, marker_map, vehicle_pose
from aerohook.vision.scene import Scene
from aerohook.vision.tracking import RoiTracker

CAM = camera_model.thesis_camera(1164, 874)
POS = [[-0.2, -0.15, 0.0], [0.2, -0.15, 0.0], [-0.2, 0.15, 0.0], [0.2, 0.15, 0.0]]


def _map(ids):
    return marker_map.parse({"size": 0.15, "marker": [{"id": i, "position": POS[i]} for i in ids]})


def _frames(mmaps, seed=5):
    ext = vehicle_pose.Extrinsic.from_params()
    rng = np.random.default_rng(seed)
    out = []
    for k, mm in enumerate(mmaps):
        t = k / 30.0
        c, s = math.cos(0.2 * t), math.sin(0.2 * t)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        out.append(Scene(mm).view(CAM, (0.05 * math.sin(t), 0.03 * t, 1.0), R, ext, noise_sigma=2.0, rng=rng, ss=1))
    return out


def test_a_marker_entering_the_view_is_found_by_the_discovery_search():
    every = 6
    frames = _frames([_map([0, 1, 2])] * 3 + [_map([0, 1, 2, 3])] * (every + 1))
    det = detect.MarkerDetector(CAM, "DICT_4X4_50", 0.15)
    tr = RoiTracker(det.detector, edge_fit=det.edge_fit, full_every=every)
    seen_at = None
    for k, img in enumerate(frames):
        corners, ids = tr.detect(img)
        got = {} if ids is None else {int(i): np.asarray(c, float).reshape(4, 2) for c, i in zip(corners, ids.ravel())}
        if 3 in got and seen_at is None:
            seen_at = k
            c, rids = det.detect_raw(img)
            ref = {int(i): np.asarray(cc, float).reshape(4, 2) for cc, i in zip(c, rids.ravel())}
            assert np.abs(got[3] - ref[3]).max() < 1.5
        if k >= 3:
            assert {0, 1, 2} <= set(got)
    # marker 3 appears at frame 3, the discovery search runs at frame ``every``: found then, and
    # never by a full-resolution search (only the first frame's)
    assert seen_at == every
    assert tr.discovery_searches >= 1 and tr.full_searches == 1


def test_bench_counts_the_markers_in_view():
    # the bench map's markers reach 0.275 m from the centre; from 0.9-1.1 m the 582x437 camera's
    # half field of view is over 0.5 m: every marker is in every frame
    cam, mmap, ext, _ = bench._flight_frames(582, 437, 2)
    assert bench.markers_in_view(cam, mmap, ext, 20) == 4 * 20
    # a camera with a tenth of the field of view (f x 10) sees no whole marker of the map
    narrow = camera_model.CameraModel([[10 * v for v in r[:2]] + [r[2]] for r in cam.K[:2]] + [cam.K[2]],
                                      cam.dist, cam.width, cam.height)
    assert bench.markers_in_view(narrow, mmap, ext, 5) == 0
