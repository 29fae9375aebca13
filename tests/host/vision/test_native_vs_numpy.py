"""The compiled per-frame numerics (aerohook.vision._vis) against independent references:
OpenCV's own solvePnPGeneric(SOLVEPNP_IPPE_SQUARE) for the IPPE poses, and the numpy/OpenCV
implementation they replaced (helpers.vision_numpy_reference: cv2.remap, cv2.undistortPoints,
cv2.projectPoints, cv2.solvePnPRefineLM) for the edge fit, the pose choice, the fused
refinement, its covariance and the body pose, on the bench's rendered flight.

Tolerances (stated, and why they are not zero):
- edge fit: corners within 0.01 px (the numpy fit computes its sample positions in float32,
  the C in double: a sample near a rounding boundary of the 8-bit level moves a crossing);
- IPPE: rotation entries within 1e-7, translations within 1e-9 m, errors within 1e-6 px
  (OpenCV's rotation vector from acos loses digits near 180 degrees, where a camera looking
  down sees a ground marker);
- fused pose: rotations within 1e-6, positions within 1e-6 m (OpenCV's LM stops after 10
  iterations, ours at convergence); covariances within 1e-4 relative.
"""
from __future__ import annotations

import copy

import cv2
import numpy as np
import pytest

from aerohook.vision import _vis, bench, detect, vehicle_pose
from aerohook.vision.pipeline import Pipeline
from helpers import vision_numpy_reference as ref


@pytest.fixture(scope="module")
def flight():
    cam, mmap, ext, frames = bench._flight_frames(1164, 874, 8)
    pipe = Pipeline(cam, mmap, ext)
    return cam, mmap, ext, frames, pipe


def _contours(pipe, img):
    c, ids = pipe.det.detect_raw(img)
    return np.concatenate([np.asarray(x, np.float64).reshape(1, 4, 2) for x in c]), ids.ravel().tolist()


def test_edge_fit_matches_the_numpy_fit(flight):
    _, _, _, frames, pipe = flight
    K, d = pipe.det.arrays
    n = 0
    for _, img in frames:
        c, _ = _contours(pipe, img)
        for kw, start in (({}, c), ({"max_move": 8.0, "max_depth": np.inf}, c + 0.8)):  # and as the tracker calls it
            got, good = _vis.edge_fit(img, np.ascontiguousarray(start), K, d, 4, **kw)
            want, good_ref = ref.edge_fit(img, start, K, d, 4, **kw)
            assert (good == good_ref).all()
            assert np.abs(got - want).max() < 0.01
            n += int(good.sum())
    assert n >= 2 * 4 * len(frames) - 2   # the fits did run (nearly every marker is fitted)


def _rot(rv):
    return cv2.Rodrigues(np.asarray(rv, float))[0]


def test_ippe_matches_opencv_solvePnPGeneric():
    from aerohook.vision import camera_model

    cam = camera_model.thesis_camera(1164, 874)
    K, d = cam.k_array(), np.ascontiguousarray(cam.dist_array().ravel())
    obj = detect.square_points(0.12)
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(300):
        # views from frontal to 70 degrees oblique, 0.3 to 4 m, anywhere in the frame
        axis = rng.normal(size=3)
        rv = axis / np.linalg.norm(axis) * rng.uniform(0.0, np.radians(70.0))
        rv = cv2.Rodrigues(_rot([np.pi, 0, 0]) @ _rot(rv))[0].ravel()
        z = rng.uniform(0.3, 4.0)
        tv = np.array([rng.uniform(-0.5, 0.5) * z, rng.uniform(-0.4, 0.4) * z, z])
        uv = cv2.projectPoints(obj, rv, tv, K, d)[0].reshape(4, 2) + rng.normal(0.0, 0.3, (4, 2))
        n, rvs, tvs, errs = cv2.solvePnPGeneric(obj, uv, K, d, flags=cv2.SOLVEPNP_IPPE_SQUARE)
        got = _vis.ippe_square(np.ascontiguousarray(uv), 0.12, K, d)
        assert n == 2 and got is not None
        for k in range(2):  # each of OpenCV's solutions is one of ours (their order may differ at a tie)
            j = int(np.argmin([np.abs(_rot(got[i, :3]) - _rot(rvs[k])).max() for i in range(2)]))
            assert np.abs(_rot(got[j, :3]) - _rot(rvs[k])).max() < 1e-7
            assert np.abs(got[j, 3:6] - tvs[k].ravel()).max() < 1e-9
            assert abs(got[j, 6] - errs[k, 0]) < 1e-6
        checked += 1
    assert checked == 300


def _far_views(cam, n: int, seed: int = 3):
    """Corners of a 0.10 m marker 2-6 m away, tilted 5-50 degrees, with 0.3 px noise: the range where
    the two IPPE poses reproject alike (ambiguous) and a prior decides."""
    rng = np.random.default_rng(seed)
    K, d = cam.k_array(), cam.dist_array()
    for _ in range(n):
        axis = rng.normal(size=3)
        axis[2] = 0.0
        R = _rot([np.pi, 0.0, 0.0]) @ _rot(axis / np.linalg.norm(axis) * np.radians(rng.uniform(5.0, 50.0)))
        z = rng.uniform(2.0, 6.0)
        t = np.array([rng.uniform(-0.3, 0.3) * z, rng.uniform(-0.2, 0.2) * z, z])
        uv = cv2.projectPoints(detect.square_points(0.10), cv2.Rodrigues(R)[0], t, K, d)[0].reshape(4, 2)
        yield R, uv + rng.normal(0.0, 0.3, (4, 2))


def test_marker_choice_matches_the_numpy_path(flight):
    """Which pose, ambiguous or not, resolved by the prior or not: the flight's edge-fitted markers
    and far views, with no prior, the true attitude, the flipped one and the other IPPE pose as priors."""
    _, _, _, frames, pipe = flight
    det = detect.MarkerDetector(pipe.det.camera, marker_size=0.10, sizes=pipe.det.sizes)
    seen = {"ambiguous": 0, "by_prior": 0}
    views = []
    for _, img in frames:
        c, ids = _contours(pipe, img)
        views += [(i, x, None) for i, x in zip(ids, det.refine_corners(img, c))]
    views += [(7, x, R) for R, x in _far_views(det.camera, 60)]
    for i, x, R_true in views:
        m0, _ = ref.solve(det, i, x)
        truth = _rot(m0.best.rvec) if R_true is None else R_true
        for prior in (None, truth, truth @ np.diag([1.0, -1.0, -1.0]), _rot(m0.alt.rvec)):
            for tol in (None, np.radians(3.0)):
                want, ok_ref = ref.solve(det, i, x, prior, tol)
                got, ok = det.solve(i, x, prior, tol)
                assert (ok, got.ambiguous, got.by_prior) == (ok_ref, want.ambiguous, want.by_prior)
                assert np.abs(_rot(got.best.rvec) - _rot(want.best.rvec)).max() < 1e-7
                assert np.abs(got.best.tvec - want.best.tvec).max() < 1e-9
                assert abs(got.best.reproj_px - want.best.reproj_px) < 1e-6
                seen["ambiguous"] += got.ambiguous
                seen["by_prior"] += got.by_prior
    assert seen["ambiguous"] > 0 and seen["by_prior"] > 0   # both branches were exercised


def test_fused_pose_and_body_pose_match_the_numpy_path(flight):
    _, mmap, ext, frames, pipe = flight
    ground = {m.id: m for m in mmap.ground()}
    compared = 0
    for _, img in frames:
        markers = pipe.det.process(img).markers
        variants = [markers, markers[:1]]
        amb = [copy.copy(m) for m in markers]
        for m in amb:
            m.ambiguous = True   # every marker ambiguous: both IPPE starts and SQPnP's
        variants.append(amb)
        for ms in variants:
            got = vehicle_pose.solve_rigid(ms, ground, pipe.det.camera, Kd=pipe.det.arrays)
            want = ref.solve_rigid(ms, ground, pipe.det.camera, Kd=pipe.det.arrays)
            assert (got is None) == (want is None)
            if got is None:
                continue
            assert got.ambiguous == want.ambiguous and got.ids == want.ids
            assert np.abs(_rot(got.rvec) - _rot(want.rvec)).max() < 1e-6
            assert np.abs(got.tvec - want.tvec).max() < 1e-6
            assert abs(got.reproj_px - want.reproj_px) < 1e-6
            if np.abs(got.rvec - want.rvec).max() < 1e-6:  # the same rotation vector (not the one 2 pi on)
                assert np.abs(got.cov6 - want.cov6).max() < 1e-4 * np.abs(want.cov6).max()
            b, bw = vehicle_pose.body_pose(got, ext), ref.body_pose(want, ext)
            assert np.abs(b.p_W - bw.p_W).max() < 1e-6 and np.abs(b.R_WB - bw.R_WB).max() < 1e-6
            assert np.abs(b.cov_ned - bw.cov_ned).max() < 1e-4 * np.abs(bw.cov_ned).max()
            # the same pose through both propagations: the Jacobian chain itself
            bs = ref.body_pose(got, ext)
            assert np.abs(b.cov_ned - bs.cov_ned).max() < 1e-9 * np.abs(bs.cov_ned).max()
            compared += 1
    assert compared >= 3 * len(frames) - 1
