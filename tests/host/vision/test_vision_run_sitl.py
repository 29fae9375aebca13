"""`aerohook vision run` (a real process, real pyserial on a pty) feeding the firmware's companion
link in the lockstep SITL: the firmware fuses the VISION_POSITION_ESTIMATE it sends (its
estimator counts camera updates, AH_ESTIMATOR_HEALTH says CAMERA_FUSED) and the pose agrees
with the truth the frames were rendered from."""
from __future__ import annotations

import json
import os
import select
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from aerohook.vision import camera_model, marker_map, vehicle_pose
from aerohook.vision.scene import Scene
from scenes import map_toml

AEROHOOK = str(Path(sys.executable).parent / "aerohook")
MAP = map_toml([{"id": 0, "position": [0.05, 0.0, 0.0]},
                {"id": 1, "position": [0.15, 0.07, 0.0], "q": [0.9238795325112867, 0.0, 0.0, 0.3826834323650898]},
                {"id": 2, "position": [-0.06, -0.07, 0.0]},
                {"id": 5, "pallet": True, "size": 0.05, "position": [0.0, 0.0, 0.0]}], size=0.06)
PALLET = np.array([0.15, -0.08, 0.0])


def _frames(tmp_path: Path, p_W, R_WB) -> tuple[Path, Path, Path]:
    mmap_path = tmp_path / "markers.toml"
    mmap_path.write_text(MAP)
    mmap = marker_map.load(mmap_path)
    cam = camera_model.thesis_camera(1164, 874)
    cam.rms = 0.2
    camera_model.save(cam, tmp_path / "camera.yaml")
    ext = vehicle_pose.Extrinsic.from_params()
    scene = Scene(mmap, pallet_pose=(PALLET, np.eye(3)))
    folder = tmp_path / "frames"
    folder.mkdir()
    rng = np.random.default_rng(0)
    for k in range(3):  # what the camera of the vehicle standing there sees (sensor noise differs)
        img = scene.view(cam, p_W, R_WB, ext, noise_sigma=2.0, rng=rng, ss=2)
        cv2.imwrite(str(folder / f"f{k}.png"), img)
    return folder, tmp_path / "camera.yaml", mmap_path


def test_vision_run_is_fused_by_the_sitl(fwlib, tmp_path):
    from aerohook.sim.sitl import LINK_COMPANION, Sitl, SitlConfig

    from aerohook.vision.pipeline import rotation_from_quat

    master, slave = os.openpty()
    tty = os.ttyname(slave)
    os.set_blocking(master, False)
    # the vehicle standing on its landing gear, disarmed: its estimator runs, the camera is ours only
    sitl = Sitl(SitlConfig(seed=1, camera_hz=0.0),
                on_tx=lambda link, data, t: os.write(master, data) if link == LINK_COMPANION else None)
    sitl.run_for(0.5)
    xi = sitl.truth.xi
    truth_p = xi[:3].copy()
    folder, cam_path, map_path = _frames(tmp_path, truth_p, rotation_from_quat(xi[3:7]))
    sitl.keep_messages = True
    proc = subprocess.Popen([AEROHOOK, "vision", "run", "--source", str(folder), "--camera", str(cam_path),
                             "--map", str(map_path), "--link", f"serial:{tty}:921600", "--fps", "15", "--loop",
                             "--duration", "5", "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        t0 = time.monotonic()
        before = sitl.diag()["camera_updates"]
        while proc.poll() is None and time.monotonic() - t0 < 40:
            r, _, _ = select.select([master], [], [], 0.002)
            if r:
                try:
                    data = os.read(master, 4096)
                except BlockingIOError:
                    data = b""
                if data:
                    sitl.send(LINK_COMPANION, data)
            # lockstep paced to the wall clock (the firmware's clock is the sim's, and the companion
            # stamps frames on it through TIMESYNC): catch up in compiled spans of at most 20 ms, so a
            # busy machine delays the bytes a little instead of letting the two clocks drift apart
            lag_s = time.monotonic() - t0 - sitl.t_us * 1e-6
            if lag_s > 0.001:
                sitl.run_for(min(lag_s, 0.02))
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
        os.close(slave)
    assert proc.returncode == 0, err
    counts = json.loads(out.strip().splitlines()[-1])
    d = sitl.diag()
    fused = d["camera_updates"] - before
    assert counts["vision_sent"] >= 20 and counts["poses_sent"] == counts["vision_sent"]
    assert counts["landing_target_sent"] >= 20
    assert counts["timesync_replies"] >= 2        # the firmware answers TIMESYNC: stamps on its clock
    # nearly every pose sent was fused (a burst while the machine is busy can land two in one firmware pass)
    assert fused >= 0.8 * counts["vision_sent"] - 3
    health = [m for m in sitl.received if m.get_type() == "AH_ESTIMATOR_HEALTH"]
    assert health and health[-1].flags & 4            # AH_EST_CAMERA_FUSED
    assert np.linalg.norm(d["xi"][:3] - truth_p) < 0.01     # the estimate holds on the camera
    assert d["pos_std"].max() < 0.03   # converged (the pre-arm check wants < 5 cm)
    print(f"vision run -> SITL: {counts['vision_sent']} VISION_POSITION_ESTIMATE sent, {fused} fused, "
          f"{counts['landing_target_sent']} LANDING_TARGET, timesync replies {counts['timesync_replies']}")


def test_vision_run_bad_link_and_map(tmp_path):
    folder, cam_path, map_path = _frames(tmp_path, (0.0, 0.0, 0.33), np.eye(3))
    r = subprocess.run([AEROHOOK, "vision", "run", "--source", str(folder), "--camera", str(cam_path), "--map",
                        str(map_path), "--link", "serial:/dev/does-not-exist:921600"], capture_output=True, text=True)
    assert r.returncode == 2 and "cannot open /dev/does-not-exist" in r.stderr and len(r.stderr.splitlines()) == 1
    dup = tmp_path / "dup.toml"
    dup.write_text(MAP + "[[marker]]\nid = 1\nposition = [1.0, 0.0, 0.0]\n")
    r = subprocess.run([AEROHOOK, "vision", "run", "--source", str(folder), "--camera", str(cam_path), "--map",
                        str(dup), "--link", "serial:loop://:921600"], capture_output=True, text=True)
    assert r.returncode == 2 and "duplicate marker id 1" in r.stderr
