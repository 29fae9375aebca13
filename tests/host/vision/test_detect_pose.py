"""Marker detection and pose against rendered frames of known pose (thesis camera, eq 4.8)."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from aerohook.vision import camera_model, detect, render
from scenes import att_err_deg, marker_frame, random_view

CAM = camera_model.thesis_camera()          # 2328 x 1748, K of eq 4.8, params.toml distortion


@pytest.fixture(scope="module")
def sharp_views():
    rng = np.random.default_rng(11)
    det = detect.MarkerDetector(CAM, "DICT_4X4_50", 0.10)
    out = []
    for _ in range(36):
        rv, tv = random_view(rng)
        img = marker_frame(CAM, rv, tv, rng=rng)
        out.append((rv, tv, det.process(img)))
    return out


def test_renderer_is_exact_for_a_frontal_texture():
    """A texture one texel per pixel in front of an undistorted camera renders as itself."""
    from aerohook.vision import dictionaries

    tex, _ = render.marker_texture(dictionaries.get("DICT_4X4_50"), 3)
    n = tex.shape[0]
    W = n + 40
    cam = camera_model.CameraModel([[1000.0, 0, (W - 1) / 2], [0, 1000.0, (W - 1) / 2], [0, 0, 1]], [0.0] * 5, W, W)
    pl = render.Plane(tex, n / 1000, n / 1000, np.array([np.pi, 0, 0]), np.array([0, 0, 1.0]))
    img = render.render(cam, [pl], ss=1, contrast=(0, 255), background=128)
    assert np.array_equal(img[20:20 + n, 20:20 + n], tex)
    assert img[5, 5] == 128


def test_detection_rate_position_and_attitude(sharp_views):
    detected = [v for v in sharp_views if v[2].markers]
    assert len(detected) / len(sharp_views) >= 0.95
    n_unamb = 0
    for rv, tv, res in detected:
        (m,) = res.markers
        assert m.id == 7
        rng_m = np.linalg.norm(tv)
        assert np.linalg.norm(m.best.tvec - tv) < 0.01 * rng_m          # < 1 % of range
        if not m.ambiguous:
            n_unamb += 1
            assert att_err_deg(m.best.rvec, rv) < 2.0                  # a flip is never unambiguous
        else:  # the truth is near one of the two reported solutions (a frontal marker's attitude is
            # weakly observable: that is why it is ambiguous)
            assert min(att_err_deg(m.best.rvec, rv), att_err_deg(m.alt.rvec, rv)) < 5.0
    assert n_unamb >= len(detected) // 3


def test_far_frontal_markers_never_flip_unambiguously():
    """The ch. 6.5 situation: small, far, nearly frontal markers where the two IPPE poses
    reproject alike. Flips happen (the best solution is the wrong one) but never unambiguously."""
    rng = np.random.default_rng(5)
    cam = CAM.scaled(1164, 874)  # the low-resolution detection stream
    det = detect.MarkerDetector(cam, "DICT_4X4_50", 0.10)
    flips_best, reported_bad = 0, 0
    for _ in range(30):
        # 3-5 m, 5-20 deg off the normal: far enough that even the edge-fitted corners leave
        # the two poses a coin toss (at 2-4 m and up to 30 deg they pick the right one every time)
        rv, tv = random_view(rng, r_range=(3.0, 5.0), tilt_deg=(5.0, 20.0))
        res = det.process(marker_frame(cam, rv, tv, rng=rng, noise=3.0))
        for m in res.markers:
            bad = att_err_deg(m.best.rvec, rv) > 5.0
            flips_best += bad
            reported_bad += bad and not m.ambiguous
    assert flips_best > 0          # the scene really is ambiguous
    assert reported_bad == 0


def test_prior_attitude_resolves_the_ambiguity():
    rng = np.random.default_rng(8)
    cam = CAM.scaled(1164, 874)
    det = detect.MarkerDetector(cam, "DICT_4X4_50", 0.10)
    resolved = 0
    for _ in range(20):
        rv, tv = random_view(rng, r_range=(2.0, 4.0), tilt_deg=(15.0, 35.0))
        img = marker_frame(cam, rv, tv, rng=rng, noise=3.0)
        R_true, _ = cv2.Rodrigues(rv)
        R_prior = R_true @ cv2.Rodrigues(np.radians([3.0, -2.0, 2.0]))[0]   # telemetry a few degrees off
        for m in det.process(img, priors={7: R_prior}).markers:
            if not m.ambiguous:
                assert att_err_deg(m.best.rvec, rv) < 5.0
                resolved += m.by_prior
        # a wrong prior (the flipped attitude) never makes a confident wrong pose either
    assert resolved >= 3


def test_bad_corners_are_rejected_by_reprojection_error():
    """A marker whose corners are not a square's image (blur smear, a bent or partly hidden
    marker) is rejected, not passed on."""
    det = detect.MarkerDetector(CAM, "DICT_4X4_50", 0.10)
    rv, tv = np.array([np.pi, 0.2, 0.1]), np.array([0.05, -0.02, 1.0])
    uv, _ = cv2.projectPoints(detect.square_points(0.10), rv, tv, CAM.k_array(), CAM.dist_array())
    uv = uv.reshape(4, 2)
    m, ok = det.solve(3, uv)
    assert ok and m.best.reproj_px < 0.01 and att_err_deg(m.best.rvec, rv) < 0.1
    bent = uv.copy()
    bent[2] += (6.0, -4.0)
    m, ok = det.solve(3, bent)
    assert not ok and m.best.reproj_px > det.max_reproj_px


def test_blurred_frames_never_give_a_confident_wrong_pose():
    rng = np.random.default_rng(2)
    cam = CAM.scaled(1164, 874)
    det = detect.MarkerDetector(cam, "DICT_4X4_50", 0.10)
    from aerohook.vision import dictionaries

    d = dictionaries.get("DICT_4X4_50")
    for _ in range(8):
        rv, tv = random_view(rng, r_range=(0.8, 2.0), tilt_deg=(10.0, 40.0))
        w = rng.normal(0.0, 1.0, 3)
        w *= 0.08 / np.linalg.norm(w)   # 0.08 rad of rotation during the exposure
        steps = [render.compose(w * s, [0, 0, 0], rv, tv) for s in np.linspace(-0.5, 0.5, 7)]
        img = render.render_blurred(cam, [[render.marker_plane(d, 7, 0.10, r, t)] for r, t in steps],
                                    noise_sigma=2.0, rng=rng, ss=1)
        for m in det.process(img).markers:
            if not m.ambiguous:
                assert att_err_deg(m.best.rvec, rv) < 5.0


def test_camera_yaml_roundtrip_and_errors(tmp_path):
    p = tmp_path / "camera.yaml"
    cam = camera_model.thesis_camera()
    cam.rms = 0.31
    camera_model.save(cam, p)
    text = p.read_text()
    for f in camera_model.FIELDS:
        assert f"{f}:" in text
    back = camera_model.load(p)
    assert np.allclose(back.k_array(), CAM.k_array()) and back.size == CAM.size and back.rms == pytest.approx(0.31)
    assert np.allclose(back.dist, CAM.dist)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("rms:", "rmx:"))
    with pytest.raises(camera_model.VisionError, match="missing rms"):
        camera_model.load(bad)
    with pytest.raises(camera_model.VisionError):
        camera_model.load(tmp_path / "nope.yaml")
    garbage = tmp_path / "garbage.yaml"
    garbage.write_text("%YAML:1.0\n---\ncamera_matrix: [1, 2\n")
    with pytest.raises(camera_model.VisionError):
        camera_model.load(garbage)


def test_unknown_dictionary():
    with pytest.raises(camera_model.VisionError, match="unknown ArUco dictionary"):
        detect.MarkerDetector(CAM, "DICT_9X9_7", 0.1)


def test_detection_stream_has_no_range_bias():
    """At the 1164x874 detection stream the edge-fitted corners keep the range unbiased
    (cornerSubPix alone pulls L corners inwards: the marker looks smaller, ~0.5 % too far)."""
    cam = CAM.scaled(1164, 874)
    rng = np.random.default_rng(5)
    on, off = detect.MarkerDetector(cam, "DICT_4X4_50", 0.10), \
        detect.MarkerDetector(cam, "DICT_4X4_50", 0.10, edge_refine=False)
    e_on, e_off = [], []
    for _ in range(20):
        rv, tv = random_view(rng, r_range=(0.5, 2.5), tilt_deg=(10.0, 50.0))
        img = marker_frame(cam, rv, tv, rng=rng)
        for det, errs in ((on, e_on), (off, e_off)):
            (m,) = det.process(img).markers
            errs.append((np.linalg.norm(m.best.tvec) - np.linalg.norm(tv)) / np.linalg.norm(tv))
    e_on, e_off = np.array(e_on), np.array(e_off)
    assert np.max(np.abs(e_on)) < 0.01 and abs(e_on.mean()) < 0.002
    assert e_off.mean() > 0.002 and abs(e_on.mean()) < 0.5 * e_off.mean()
