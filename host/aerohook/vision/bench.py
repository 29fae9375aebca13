"""``aerohook bench vision``: frames per second of the detection, at the thesis's 2328x1748 and
the 1164x874 detection stream, on the same rendered flight (a vehicle drifting and turning
1 m above a field of markers, 30 frames per second):

- raw:      ``ArucoDetector.detectMarkers`` alone with OpenCV's sub-pixel corners
            (``CORNER_REFINE_SUBPIX``), the reference: what OpenCV gives for the job by itself;
- pipeline: our whole per-frame work (detection, edge-fitted corners in place of ArUco's
            cornerSubPix, both IPPE poses, the fused body pose, covariance, jump gate)
            -> overhead = pipeline / raw time - 1 (goal <= 10 %); also the same pipeline with
            ArUco's cornerSubPix instead of the edge fit, and the overhead against
            ``detectMarkers`` without any corner refinement (the bare detection, for scale);
- tracking: the pipeline searching only around the predicted markers (goal >= 3x the
            full-frame pipeline's rate at the same detection rate).

The detection rates are the markers each mode found (after the reprojection check for the
pipelines) over the markers wholly in view, counted from the flight's true poses.

All of them run interleaved frame by frame in one process, so a busy machine disturbs them
alike. Each call is timed by the CPU time of the calling thread (OpenCV on one thread runs
there; time spent waiting for a core on a shared machine is not counted) and by the wall
clock; a pass is the mean over the frames, the figures the median of the passes. The Pi 4 rate
is estimated from them with the ratio of single-core speeds (Cortex-A72 at 1.5 GHz vs. this
machine), an engineering factor, printed.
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
        t, p, R = _flight_pose(k)
        frames.append((t, scene.view(cam, p, R, ext, noise_sigma=2.0, rng=rng, ss=1)))
    return cam, mmap, ext, frames


def _flight_pose(k: int) -> tuple[float, tuple[float, float, float], np.ndarray]:
    """(t, body position in {W}, R_WB) of the bench flight's frame ``k``."""
    t = k / 30.0
    p = (0.25 * math.sin(0.8 * t), 0.15 * math.cos(0.6 * t), 1.0 + 0.1 * math.sin(0.5 * t))
    c, s = math.cos(0.4 * t), math.sin(0.4 * t)
    return t, p, np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def markers_in_view(cam, mmap, ext, n: int, border_px: float = 2.0) -> int:
    """How many (frame, marker) sightings the bench flight offers: markers whose four corners
    project into the frame (``border_px`` inside it) in front of the camera, from the true poses."""
    import cv2

    from .marker_map import corners_in_parent

    X = np.concatenate([corners_in_parent(m) for m in mmap.markers.values()])   # 4M x 3 in {W}
    K, d = cam.k_array(), cam.dist_array()
    total = 0
    for k in range(n):
        _, p, R_WB = _flight_pose(k)
        R_WC = R_WB @ ext.R_BC
        Xc = (X - (np.asarray(p) + R_WB @ ext.p_B)) @ R_WC           # rows: R_WC^T (X - p_WC)
        uv = cv2.projectPoints(Xc, np.zeros(3), np.zeros(3), K, d)[0].reshape(-1, 4, 2)
        inside = (uv[..., 0] >= border_px) & (uv[..., 0] <= cam.width - 1 - border_px) & \
            (uv[..., 1] >= border_px) & (uv[..., 1] <= cam.height - 1 - border_px) & (Xc[:, 2].reshape(-1, 4) > 0)
        total += int(inside.all(1).sum())
    return total


MODES = ("raw", "raw_contour", "pipeline", "tracking", "no_edges")
STAGES = ("detect", "edge_fit", "marker_poses", "fused_pose", "body_pose", "priors")


def stage_breakdown(cam, mmap, ext, frames, reps: int, clock) -> dict[str, float]:
    """Per-stage time of the full-frame pipeline [ms per frame, median of ``reps`` passes]: ArUco's
    detection, the edge fit, both IPPE poses with the choice (all markers), the fused pose of each
    marker set, the body pose, the attitude priors, and the rest (the jump gate, the bookkeeping).
    Measured on a separate pass with each stage wrapped by the clock (the wrappers' own cost, about
    a microsecond each, lands in the stages)."""
    from . import vehicle_pose
    from .pipeline import Pipeline

    pipe = Pipeline(cam, mmap, ext)
    acc = dict.fromkeys(STAGES, 0.0)

    def timed(fn, stage):
        def run(*a, **kw):
            c0 = clock()
            try:
                return fn(*a, **kw)
            finally:
                acc[stage] += clock() - c0
        return run

    det = pipe.det
    det.detect_raw = timed(det.detect_raw, "detect")
    det.refine_corners = timed(det.refine_corners, "edge_fit")
    det.solve_all = timed(det.solve_all, "marker_poses")
    saved = {n: getattr(vehicle_pose, n) for n in ("solve_rigid", "body_pose", "ground_priors")}
    passes: dict[str, list[float]] = {k: [] for k in (*STAGES, "rest", "total")}
    try:
        vehicle_pose.solve_rigid = timed(saved["solve_rigid"], "fused_pose")
        vehicle_pose.body_pose = timed(saved["body_pose"], "body_pose")
        vehicle_pose.ground_priors = timed(saved["ground_priors"], "priors")
        for _ in range(reps):
            for k in acc:
                acc[k] = 0.0
            total = 0.0
            for t, img in frames:
                c0 = clock()
                pipe.process(img, t)
                total += clock() - c0
            for k in STAGES:
                passes[k].append(1e3 * acc[k] / len(frames))
            passes["rest"].append(1e3 * (total - sum(acc.values())) / len(frames))
            passes["total"].append(1e3 * total / len(frames))
    finally:
        for n, fn in saved.items():
            setattr(vehicle_pose, n, fn)
    return {k: statistics.median(v) for k, v in passes.items()}


def run(sizes=((2328, 1748), (1164, 874)), n_frames: int = 40, reps: int = 5, progress: bool = True,
        threads: int = 1) -> list[dict]:
    import cv2

    from .detect import detector_parameters
    from .pipeline import Pipeline

    # one core by default, as the Pi's pipeline thread (and a fair ratio); with more threads
    # only the wall clock means anything (the workers' CPU time is not the caller's)
    cv2.setNumThreads(threads)
    clock = time.thread_time if threads == 1 else time.perf_counter
    out = []
    for w, h in sizes:
        cam, mmap, ext, frames = _flight_frames(w, h, n_frames)
        pipe = Pipeline(cam, mmap, ext)
        plain = Pipeline(cam, mmap, ext)
        plain.det.edge_refine = False  # ArUco's cornerSubPix instead of the edge fit
        raw_det = cv2.aruco.ArucoDetector(pipe.det.dictionary, detector_parameters(refine=True))
        contour_det = cv2.aruco.ArucoDetector(pipe.det.dictionary, detector_parameters(refine=False))

        def raw(t, img, d=raw_det):
            _, ids, _ = d.detectMarkers(img)
            return 0 if ids is None else len(ids)

        def raw_contour(t, img, d=contour_det):
            _, ids, _ = d.detectMarkers(img)
            return 0 if ids is None else len(ids)

        def full(t, img, p=pipe):
            return p.process(img, t).n_markers

        def no_edges(t, img, p=plain):
            return p.process(img, t).n_markers

        cpu = {k: [] for k in MODES}
        wall = {k: [] for k in MODES}
        found = {}
        searches = (0, 0)
        for r in range(reps):
            tp = Pipeline(cam, mmap, ext, track=True)  # a fresh tracker per pass: it starts with a full search

            def tracked(t, img, p=tp):
                return p.process(img, t).n_markers

            fns = {"raw": raw, "raw_contour": raw_contour, "pipeline": full, "tracking": tracked, "no_edges": no_edges}
            acc_c = dict.fromkeys(MODES, 0.0)
            acc_w = dict.fromkeys(MODES, 0.0)
            nf = dict.fromkeys(MODES, 0)
            for t, img in frames:
                for name in MODES:
                    fn = fns[name]
                    w0, c0 = time.perf_counter(), clock()
                    nf[name] += fn(t, img)
                    acc_c[name] += clock() - c0
                    acc_w[name] += time.perf_counter() - w0
            for name in MODES:
                cpu[name].append(acc_c[name] / len(frames))
                wall[name].append(acc_w[name] / len(frames))
                found[name] = nf[name]
            searches = (tp.tracker.full_searches, tp.tracker.roi_searches, tp.tracker.discovery_searches)
            if progress:
                print(f"  {w}x{h}: pass {r + 1}/{reps}", flush=True)
        stages = stage_breakdown(cam, mmap, ext, frames, reps, clock)
        in_view = markers_in_view(cam, mmap, ext, n_frames)
        med = {k: statistics.median(v) for k, v in cpu.items()}
        medw = {k: statistics.median(v) for k, v in wall.items()}
        row = {"size": f"{w}x{h}", "frames": n_frames, "reps": reps, "threads": threads,
               "clock": "thread CPU time" if threads == 1 else "wall clock",
               "fps_raw": 1 / med["raw"], "fps_raw_contour": 1 / med["raw_contour"],
               "fps_pipeline": 1 / med["pipeline"], "fps_tracking": 1 / med["tracking"],
               "overhead": med["pipeline"] / med["raw"] - 1.0,
               "tracking_speedup": med["pipeline"] / med["tracking"],
               "overhead_with_cornersubpix": med["no_edges"] / med["raw"] - 1.0,
               "overhead_vs_bare_detection": med["pipeline"] / med["raw_contour"] - 1.0,
               "wall_fps_raw": 1 / medw["raw"], "wall_fps_pipeline": 1 / medw["pipeline"],
               "wall_fps_tracking": 1 / medw["tracking"],
               "wall_overhead": medw["pipeline"] / medw["raw"] - 1.0,
               "wall_tracking_speedup": medw["pipeline"] / medw["tracking"],
               "markers_raw": found["raw"], "markers_pipeline": found["pipeline"],
               "markers_tracking": found["tracking"],
               "markers_in_view": in_view, "detection_rate_raw": found["raw"] / max(in_view, 1),
               "detection_rate_pipeline": found["pipeline"] / max(in_view, 1),
               "detection_rate_tracking": found["tracking"] / max(in_view, 1),
               "tracking_full_searches": searches[0], "tracking_roi_searches": searches[1],
               "tracking_discovery_searches": searches[2],
               "pi4_fps_pipeline": 1 / med["pipeline"] / PI4_SLOWDOWN,
               "pi4_fps_tracking": 1 / med["tracking"] / PI4_SLOWDOWN,
               "stages_ms": stages, "raw_ms": 1e3 * med["raw"]}
        row["overhead_goal_met"] = row["overhead"] <= 0.10
        row["tracking_goal_met"] = row["tracking_speedup"] >= 3.0 and row["markers_tracking"] >= row["markers_pipeline"]
        out.append(row)
    return out


def format_result(rows: list[dict]) -> str:
    def met(ok: bool) -> str:
        return "met" if ok else "NOT met"

    lines = [f"aerohook bench vision ({rows[0]['threads']} OpenCV thread(s), {rows[0]['clock']}, median of "
             f"{rows[0]['reps']} passes over the same rendered flight)" if rows else "aerohook bench vision"]
    for r in rows:
        lines.append(f"  {r['size']}: raw detectMarkers (sub-pixel corners) {r['fps_raw']:.1f} fps, pipeline "
                     f"{r['fps_pipeline']:.1f} fps (overhead {100 * r['overhead']:+.1f} %, goal <= 10 %: "
                     f"{met(r['overhead_goal_met'])}), tracking {r['fps_tracking']:.1f} fps "
                     f"({r['tracking_speedup']:.2f}x the full frame, goal >= 3x: {met(r['tracking_goal_met'])})")
        lines.append(f"    overhead with ArUco's cornerSubPix instead of the edge fit "
                     f"{100 * r['overhead_with_cornersubpix']:+.1f} %; against detectMarkers without corner "
                     f"refinement ({r['fps_raw_contour']:.1f} fps) {100 * r['overhead_vs_bare_detection']:+.1f} %")
        st = r["stages_ms"]
        lines.append(f"    per stage [ms/frame, instrumented pass]: raw detectMarkers {r['raw_ms']:.3f}; pipeline "
                     + ", ".join(f"{k.replace('_', ' ')} {st[k]:.3f}" for k in (*STAGES, "rest"))
                     + f" (total {st['total']:.3f}; after detection {st['total'] - st['detect']:.3f})")
        lines.append(f"    wall clock: raw {r['wall_fps_raw']:.1f} fps, pipeline {r['wall_fps_pipeline']:.1f} fps "
                     f"({100 * r['wall_overhead']:+.1f} %), tracking {r['wall_fps_tracking']:.1f} fps "
                     f"({r['wall_tracking_speedup']:.2f}x)")
        lines.append(f"    markers found: raw {r['markers_raw']}, pipeline {r['markers_pipeline']} (after the "
                     f"reprojection check), tracking {r['markers_tracking']} ({r['tracking_full_searches']} full-frame, "
                     f"{r['tracking_discovery_searches']} multi-scale discovery and {r['tracking_roi_searches']} window "
                     f"searches in the last pass) of {r['markers_in_view']} in view: detection rate raw "
                     f"{100 * r['detection_rate_raw']:.1f} %, pipeline {100 * r['detection_rate_pipeline']:.1f} %, "
                     f"tracking {100 * r['detection_rate_tracking']:.1f} %; Pi 4 estimate "
                     f"(/{PI4_SLOWDOWN:g}): pipeline {r['pi4_fps_pipeline']:.1f} fps, tracking "
                     f"{r['pi4_fps_tracking']:.1f} fps")
    return "\n".join(lines)
