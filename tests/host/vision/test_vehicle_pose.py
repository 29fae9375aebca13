"""Markers -> body pose in {W} (several fused) and the pallet, against rendered views of known pose."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aerohook.vision import camera_model, detect, marker_map, pipeline, vehicle_pose
from aerohook.vision.scene import Scene
from scenes import map_toml

MAP_TOML = map_toml([{"id": 0, "position": [0.0, 0.0, 0.0]},
                     {"id": 1, "position": [0.35, 0.0, 0.0], "q": [0.7071067811865476, 0.0, 0.0, 0.7071067811865476]},
                     {"id": 2, "position": [0.0, 0.35, 0.0]},
                     {"id": 3, "position": [-0.35, -0.25, 0.0]},
                     {"id": 9, "size": 0.10, "pallet": True, "position": [0.0, 0.0, 0.12]}], size=0.15)


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


@pytest.fixture(scope="module")
def setup():
    mmap = marker_map.parse(__import__("tomllib").loads(MAP_TOML))
    cam = camera_model.thesis_camera(1164, 874)
    ext = vehicle_pose.Extrinsic.from_params()
    return mmap, cam, ext


def test_map_errors(tmp_path):
    with pytest.raises(marker_map.VisionError, match="duplicate marker id 0"):
        marker_map.parse({"marker": [{"id": 0, "position": [0, 0, 0]}, {"id": 0, "position": [1, 0, 0]}]})
    with pytest.raises(marker_map.VisionError, match="not in DICT_4X4_50"):
        marker_map.parse({"marker": [{"id": 50, "position": [0, 0, 0]}]})
    with pytest.raises(marker_map.VisionError, match="unknown ArUco dictionary"):
        marker_map.parse({"dictionary": "DICT_1X1", "marker": [{"id": 0, "position": [0, 0, 0]}]})
    with pytest.raises(marker_map.VisionError, match="unit quaternion"):
        marker_map.parse({"marker": [{"id": 0, "position": [0, 0, 0], "q": [1, 1, 0, 0]}]})
    p = tmp_path / "m.toml"
    p.write_text("[[marker]\nid = 0")
    with pytest.raises(marker_map.VisionError, match="not TOML"):
        marker_map.load(p)


@pytest.mark.parametrize("p_W, yaw, roll", [((0.05, -0.03, 1.0), 0.3, 0.05), ((0.1, 0.1, 1.4), -1.2, -0.1),
                                            ((-0.05, 0.0, 0.7), 2.5, 0.08)])
def test_body_pose_from_several_markers(setup, p_W, yaw, roll):
    mmap, cam, ext = setup
    scene = Scene(mmap, pallet_pose=(np.array([0.3, -0.3, 0.0]), rot_z(0.4)))
    R_WB = rot_z(yaw) @ rot_x(roll)
    img = scene.view(cam, p_W, R_WB, ext, noise_sigma=2.0, rng=np.random.default_rng(1), ss=2)
    pipe = pipeline.Pipeline(cam, mmap, ext)
    res = pipe.process(img, 0.0)
    assert res.status == "sent" and len(res.body.ids) >= (3 if p_W[2] >= 1.0 else 1)
    assert np.linalg.norm(res.body.p_W - p_W) < 0.01 * np.linalg.norm(p_W)
    assert math.degrees(detect.rotation_angle(res.body.R_WB, R_WB)) < 1.0
    sd = np.sqrt(np.diag(res.body.cov_ned))
    assert np.all(sd[:3] > 1e-4) and np.all(sd[:3] < 0.05) and np.all(sd[3:] < math.radians(3))
    # the error is consistent with the covariance (generous: 5 sigma, the floor of the noise is assumed)
    err = np.abs(np.array([res.body.p_W[1], res.body.p_W[0], -res.body.p_W[2]]) -
                 np.array([p_W[1], p_W[0], -p_W[2]]))
    assert np.all(err < 5 * sd[:3] + 1e-3)
    # the pallet: seen through the body pose
    if res.pallet is not None:
        p_WP, R_WP = res.pallet
        assert np.linalg.norm(p_WP - [0.3, -0.3, 0.0]) < 0.02
        assert math.degrees(detect.rotation_angle(R_WP, rot_z(0.4))) < 5.0


def test_covariance_grows_with_range(setup):
    _, cam, ext = setup
    mmap = marker_map.parse({"size": 0.15, "marker": [{"id": 0, "position": [0.0, 0.0, 0.0]}]})  # one marker
    scene = Scene(mmap)
    sds = []
    for h in (0.6, 1.2):
        # seen 22 deg off its normal: one marker, unambiguous at both ranges
        img = scene.view(cam, (0.4 * h, 0.0, h), rot_z(0.2), ext, noise_sigma=2.0, rng=np.random.default_rng(2))
        res = pipeline.Pipeline(cam, mmap, ext).process(img, 0.0)
        sds.append(np.sqrt(res.body.cov_ned[2, 2]))
    assert sds[1] > 2.5 * sds[0]  # depth error ~ range^2 / marker size


def test_jump_gate_and_reset_counter(setup):
    mmap, cam, ext = setup
    scene = Scene(mmap)
    pipe = pipeline.Pipeline(cam, mmap, ext)
    here = scene.view(cam, (0.0, 0.0, 1.0), rot_z(0.1), ext)
    # the same markers but the map "moved" by 0.6 m: what a wrong relocalisation looks like
    there = scene.view(cam, (0.6, 0.0, 1.0), rot_z(0.1), ext)
    assert pipe.process(here, 0.0).status == "sent"
    assert pipe.process(there, 0.05).status == "jump"
    assert pipe.process(here, 0.10).status == "sent"      # back: the jump was an outlier
    assert pipe.reset_counter == 0
    statuses = [pipe.process(there, 0.15 + 0.05 * k).status for k in range(3)]
    assert statuses == ["jump", "jump", "sent"] and pipe.reset_counter == 1 and pipe.c.resets == 1


def test_mavlink_fields_frames(setup):
    """ENU/FLU -> NED/FRD at the boundary: a vehicle 1 m up facing north (yaw ENU +90 deg) is
    z_ned = -1 and yaw_ned = 0."""
    body = vehicle_pose.BodyPose(np.array([2.0, 3.0, 1.0]), rot_z(math.pi / 2), np.eye(6), 0.1, [0])
    p, rpy, cov = pipeline.mavlink_fields(body)
    assert np.allclose(p, [3.0, 2.0, -1.0]) and np.allclose(rpy, [0.0, 0.0, 0.0], atol=1e-12)
    assert len(cov) == 21 and cov[0] == 1.0 and cov[6] == 1.0 and cov[1] == 0.0


def test_landing_target_fields():
    """The pallet at (0.3, -0.3, 0) ENU turned 0.4 rad about z: NED (-0.3, 0.3, 0), heading
    pi/2 - 0.4 from north (clockwise) in NED."""
    p, q = pipeline.pallet_fields(np.array([0.3, -0.3, 0.0]), rot_z(0.4))
    assert np.allclose(p, [-0.3, 0.3, 0.0])
    w, x, y, z = q
    assert abs(w * w + x * x + y * y + z * z - 1) < 1e-12
    assert math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)) == pytest.approx(math.pi / 2 - 0.4)
    assert abs(2 * (w * y - z * x)) < 1e-12  # level: no pitch
