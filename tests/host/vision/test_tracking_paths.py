"""The tracker's two searches around the predicted markers, each on its own: the window search
finds what the full-frame search finds, and the edge tracking never keeps a marker that is not
the one it tracked (its code is read back bit for bit); the MAVLink pose's closed-form Jacobian
against finite differences."""
from __future__ import annotations

import math

import cv2
import numpy as np

from aerohook.vision import bench, camera_model, detect, marker_map, vehicle_pose
from aerohook.vision.scene import Scene
from aerohook.vision.tracking import RoiTracker

CAM = camera_model.thesis_camera(1164, 874)


def _flight(mmaps, n, seed=3):
    """Frames of a slow drift over the maps (frame k rendered from mmaps[k])."""
    ext = vehicle_pose.Extrinsic.from_params()
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        t = k / 30.0
        yaw = 0.3 * t
        c, s = math.cos(yaw), math.sin(yaw)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        p = (0.1 * math.sin(t), 0.05 * t, 1.0)
        out.append(Scene(mmaps[k]).view(CAM, p, R, ext, noise_sigma=2.0, rng=rng, ss=1))
    return out


def _map(ids):
    pos = [[-0.2, -0.15, 0.0], [0.2, -0.15, 0.0], [-0.2, 0.15, 0.0], [0.2, 0.15, 0.0]]
    return marker_map.parse({"size": 0.15, "marker": [{"id": i, "position": q} for i, q in zip(ids, pos)]})


def _by_id(corners, ids):
    return {} if ids is None else {int(i): np.asarray(c, float).reshape(4, 2) for c, i in zip(corners, np.ravel(ids))}


def test_window_search_alone_finds_what_the_full_frame_finds():
    _, _, _, frames = bench._flight_frames(1164, 874, 8)
    det = detect.MarkerDetector(CAM, "DICT_4X4_50", 0.15)
    tr = RoiTracker(det.detector)          # no edge fit: windows only
    for _, img in frames:
        got = _by_id(*tr.detect(img))
        ref = _by_id(*det.detect_raw(img))
        assert set(got) == set(ref) and len(ref) == 4
        for i in ref:
            assert np.abs(got[i] - ref[i]).max() < 1.5
    assert tr.edge_tracked == 0 and tr.full_searches <= 2 and tr.roi_searches >= 4 * (len(frames) - 2)


def test_edge_tracking_never_keeps_a_swapped_marker():
    """The markers swap places between two frames (same outlines, other codes): the edge fit
    finds every predicted outline, but none reads as the marker it tracked, so each id is
    reported where it really is now."""
    a, b = _map([0, 1, 2, 3]), _map([1, 0, 3, 2])
    frames = _flight([a] * 5 + [b] * 2, 7)
    det = detect.MarkerDetector(CAM, "DICT_4X4_50", 0.15)
    tr = RoiTracker(det.detector, edge_fit=det.edge_fit)
    for img in frames[:5]:
        tr.detect(img)
    assert tr.edge_tracked >= 4 * 3      # tracked by the edges before the swap
    kept = []
    for img in frames[5:]:
        before = tr.edge_tracked
        got = _by_id(*tr.detect(img))
        kept.append(tr.edge_tracked - before)
        c, ids = det.detect_raw(img)
        ref = _by_id(det.refine_corners(img, c), ids)
        assert set(got) == set(ref) == {0, 1, 2, 3}
        for i in ref:
            assert np.abs(got[i] - ref[i]).max() < 1.5, i
    assert kept[0] == 0    # the swap: every outline fits, no code reads as the tracked marker's


def test_edge_tracked_corners_are_the_edge_fit():
    """Corners found by edge tracking are as accurate as the full detection's edge-fitted ones."""
    frames = _flight([_map([0, 1, 2, 3])] * 6, 6, seed=4)
    det = detect.MarkerDetector(CAM, "DICT_4X4_50", 0.15)
    tr = RoiTracker(det.detector, edge_fit=det.edge_fit)
    n = 0
    for img in frames:
        corners, ids = tr.detect(img)
        c, rids = det.detect_raw(img)
        ref = _by_id(det.refine_corners(img, c), rids)
        for cc, i, fitted in zip(corners, np.ravel(ids), tr.refined):
            if fitted:  # (a full search's corners are ArUco's: the detector fits them afterwards)
                n += 1
                assert np.abs(cc.reshape(4, 2) - ref[int(i)]).max() < 0.25
    assert n >= 4 * (len(frames) - 2)


def test_mavlink_pose_jacobian_against_finite_differences():
    ext = vehicle_pose.Extrinsic.from_params()
    rng = np.random.default_rng(0)

    def f(x):  # T_CW -> body pose -> MAVLink's NED position and roll, pitch, yaw
        R_CW = cv2.Rodrigues(x[:3])[0]
        R_WB = R_CW.T @ ext.R_BC.T
        return vehicle_pose.ned_pose(-R_CW.T @ x[3:] - R_WB @ ext.p_B, R_WB)

    for _ in range(20):
        x = np.r_[rng.normal(0.0, 1.2, 3), rng.normal(0.0, 1.0, 3)]
        Jn = np.empty((6, 6))
        for k in range(6):
            e = np.zeros(6)
            e[k] = 1e-6
            df = f(x + e) - f(x - e)
            df[3:] = (df[3:] + np.pi) % (2 * np.pi) - np.pi
            Jn[:, k] = df / 2e-6
        assert np.abs(vehicle_pose.mavlink_jacobian(x[:3], x[3:], ext) - Jn).max() < 1e-6


def test_vision_run_tracks(tmp_path, capsys):
    """`aerohook vision run --track`: every frame of a looped folder gives a pose sent."""
    import json

    from aerohook import cli
    from scenes import map_toml

    (tmp_path / "markers.toml").write_text(map_toml([{"id": i, "position": q} for i, q in
                                                     enumerate([[-0.2, -0.15, 0.0], [0.2, -0.15, 0.0],
                                                                [-0.2, 0.15, 0.0], [0.2, 0.15, 0.0]])], size=0.15))
    cam = camera_model.thesis_camera(1164, 874)
    cam.rms = 0.2
    camera_model.save(cam, tmp_path / "camera.yaml")
    frames = tmp_path / "frames"
    frames.mkdir()
    for k, img in enumerate(_flight([_map([0, 1, 2, 3])] * 3, 3)):
        cv2.imwrite(str(frames / f"f{k}.png"), img)
    rc = cli.main(["vision", "run", "--source", str(frames), "--camera", str(tmp_path / "camera.yaml"), "--map",
                   str(tmp_path / "markers.toml"), "--link", "serial:loop://:921600", "--loop", "--duration", "1.5",
                   "--track", "--json"])
    counts = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rc == 0 and counts["frames"] >= 3 and counts["poses_sent"] == counts["frames"]
