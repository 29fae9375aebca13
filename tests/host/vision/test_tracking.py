"""Region-of-interest tracking finds what the full-frame search finds on a rendered flight, searching
only windows around the predicted markers; the bench's figures are well formed."""
from __future__ import annotations

import numpy as np

from aerohook.vision import bench
from aerohook.vision.pipeline import Pipeline


def test_tracking_finds_the_same_markers():
    cam, mmap, ext, frames = bench._flight_frames(1164, 874, 12)
    full = Pipeline(cam, mmap, ext)
    tracked = Pipeline(cam, mmap, ext, track=True)
    for t, img in frames:
        a, b = full.process(img, t), tracked.process(img, t)
        assert a.n_markers == b.n_markers and a.status == b.status == "sent"
        assert np.linalg.norm(a.body.p_W - b.body.p_W) < 1e-3
    tr = tracked.tracker
    # after the first frames every marker is found around its prediction, by its edges or in a window
    assert tr.full_searches <= 2 and tr.edge_tracked + tr.roi_searches >= 4 * (len(frames) - 2)
    assert tr.edge_tracked >= 3 * (len(frames) - 2)
    windows = tr._windows(frames[-1][1].shape)
    area = sum((x1 - x0) * (y1 - y0) for (x0, y0, x1, y1), _ in windows)
    assert area < 0.5 * cam.width * cam.height


def test_bench_rows():
    rows = bench.run(sizes=((582, 437),), n_frames=4, reps=1, progress=False)
    (r,) = rows
    assert r["size"] == "582x437" and r["fps_raw"] > 0 and r["fps_pipeline"] > 0 and r["fps_tracking"] > 0
    assert r["markers_raw"] >= r["markers_pipeline"] > 0
    assert r["markers_in_view"] == 4 * 4 and r["detection_rate_pipeline"] == r["markers_pipeline"] / 16
