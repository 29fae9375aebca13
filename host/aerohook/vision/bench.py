"""``aerohook bench vision``: frames per second of the detection, at the thesis's 2328x1748 and
the 1164x874 detection stream, on the same rendered flight (a vehicle drifting and turning
1 m above a field of markers, 30 frames per second):

- raw:      ``ArucoDetector.detectMarkers`` alone (same detector parameters as ours);
- pipeline: our whole per-frame work (detection, edge-fitted corners, both IPPE poses, the
            fused body pose, covariance, jump gate) -> overhead = pipeline / raw time - 1
            (goal <= 10 %), and the same without the edge-fitted corners (their share);
- tracking: the pipeline searching only around the predicted markers (goal >= 3x the
            full-frame rate at the same detection rate).

Median of ``reps`` passes over the frames; the Pi 4 rate is estimated from them with the ratio
of single-core speeds (Cortex-A72 at 1.5 GHz vs. this machine), an engineering factor, printed.
"""
from __future__ import annotations

import math
import statistics
import time

import numpy as np

PI4_SLOWDOWN = 5.0   # single-thread OpenCV on a Cortex-A72 @ 1.5 GHz vs. a desktop x86 core (estimate)


def _flight_frames(width: int, height: int, n: int, seed: int = 0):
    from . import camera_model, marker_map, vehicle_pose
    from .scene import Scene

    # four ground markers around the take-off spot (what the camera has in view in the thesis's room)
    rows = [{"id": k, "position": [0.4 * (k % 2) - 0.2, 0.3 * (k // 2) - 0.15, 0.0]} for k in range(4)]
    mmap = marker_map.parse({"size": 0.15, "marker": rows}, "bench map")
    cam = camera_model.thesis_camera(width, height)
    ext = vehicle_pose.Extrinsic.from_params()
    scene = Scene(mmap)
    rng = np.random.default_rng(seed)
    frames = []
    for k in range(n):
        t = k / 30.0
        p = (0.25 * math.sin(0.8 * t), 0.15 * math.cos(0.6 * t), 1.0 + 0.1 * math.sin(0.5 * t))
        yaw = 0.4 * t
        c, s = math.cos(yaw), math.sin(yaw)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        frames.append((t, scene.view(cam, p, R, ext, noise_sigma=2.0, rng=rng, ss=1)))
    return cam, mmap, ext, frames


def run(sizes=((2328, 1748), (1164, 874)), n_frames: int = 40, reps: int = 5, progress: bool = True) -> list[dict]:
    import cv2

    from .pipeline import Pipeline

    cv2.setNumThreads(1)  # one core, as the Pi's pipeline thread (and a fair ratio)
    out = []
    for w, h in sizes:
        cam, mmap, ext, frames = _flight_frames(w, h, n_frames)
        pipe = Pipeline(cam, mmap, ext)
        plain = Pipeline(cam, mmap, ext)
        plain.det.edge_refine = False  # the same without the edge-fitted corners: their share of the cost
        raw_det = pipe.det.detector

        def raw(t, img):
            _, ids, _ = raw_det.detectMarkers(img)
            return 0 if ids is None else len(ids)

        def full(t, img, p=pipe):
            return p.process(img, t).n_markers

        def no_edges(t, img, p=plain):
            return p.process(img, t).n_markers

        times = {"raw": [], "pipeline": [], "tracking": [], "no_edges": []}
        found = {}
        for r in range(reps):
            # the three interleaved frame by frame: a busy machine disturbs them alike
            tp = Pipeline(cam, mmap, ext, track=True)  # a fresh tracker per pass: it starts with a full search

            def tracked(t, img, p=tp):
                return p.process(img, t).n_markers

            acc = {"raw": 0.0, "pipeline": 0.0, "tracking": 0.0, "no_edges": 0.0}
            nf = {"raw": 0, "pipeline": 0, "tracking": 0, "no_edges": 0}
            for t, img in frames:
                for name, fn in (("raw", raw), ("pipeline", full), ("tracking", tracked), ("no_edges", no_edges)):
                    t0 = time.perf_counter()
                    nf[name] += fn(t, img)
                    acc[name] += time.perf_counter() - t0
            for name in acc:
                times[name].append(acc[name] / len(frames))
                found[name] = nf[name]
            if progress:
                print(f"  {w}x{h}: pass {r + 1}/{reps}", flush=True)
        med = {k: statistics.median(v) for k, v in times.items()}
        out.append({"size": f"{w}x{h}", "frames": n_frames, "reps": reps,
                    "fps_raw": 1 / med["raw"], "fps_pipeline": 1 / med["pipeline"], "fps_tracking": 1 / med["tracking"],
                    "overhead": med["pipeline"] / med["raw"] - 1.0, "tracking_speedup": med["pipeline"] / med["tracking"],
                    "overhead_without_edge_refine": med["no_edges"] / med["raw"] - 1.0,
                    "markers_raw": found["raw"], "markers_pipeline": found["pipeline"],
                    "markers_tracking": found["tracking"],
                    "pi4_fps_pipeline": 1 / med["pipeline"] / PI4_SLOWDOWN,
                    "pi4_fps_tracking": 1 / med["tracking"] / PI4_SLOWDOWN})
    return out


def format_result(rows: list[dict]) -> str:
    lines = ["aerohook bench vision (one core, median of passes over the same rendered flight)"]
    for r in rows:
        lines.append(f"  {r['size']}: raw detectMarkers {r['fps_raw']:.1f} fps, pipeline {r['fps_pipeline']:.1f} fps "
                     f"(overhead {100 * r['overhead']:+.1f} %, goal <= 10 %), tracking {r['fps_tracking']:.1f} fps "
                     f"({r['tracking_speedup']:.2f}x the full frame, goal >= 3x)")
        lines.append(f"    overhead without the edge-fitted corners {100 * r['overhead_without_edge_refine']:+.1f} %")
        lines.append(f"    markers found: raw {r['markers_raw']}, pipeline {r['markers_pipeline']} (after the "
                     f"reprojection check), tracking {r['markers_tracking']}; Pi 4 estimate (/{PI4_SLOWDOWN:g}): "
                     f"pipeline {r['pi4_fps_pipeline']:.1f} fps, tracking {r['pi4_fps_tracking']:.1f} fps")
    return "\n".join(lines)
