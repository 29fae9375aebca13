"""`aerohook vision detect`: the JSON line contract, corrupt frames skipped and counted, bad input."""
from __future__ import annotations

import json

import cv2
import numpy as np

from aerohook import cli
from aerohook.vision import camera_model
from scenes import att_err_deg, marker_frame, random_view


def _setup(tmp_path, n=4):
    cam = camera_model.thesis_camera(1164, 874)
    cam.rms = 0.2
    camera_model.save(cam, tmp_path / "camera.yaml")
    frames = tmp_path / "frames"
    frames.mkdir()
    rng = np.random.default_rng(4)
    truth = {}
    for k in range(n):
        rv, tv = random_view(rng, r_range=(0.6, 1.5), tilt_deg=(20, 45))
        cv2.imwrite(str(frames / f"f{k:03d}.png"), marker_frame(cam, rv, tv, marker_id=3, rng=rng))
        truth[f"f{k:03d}.png"] = (rv, tv)
    (frames / "f001b.png").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00garbage")   # a corrupt frame in the middle
    cv2.imwrite(str(frames / "f999.png"), np.full((874, 1164), 90, np.uint8))  # no marker
    return cam, frames, truth


def test_detect_writes_one_line_per_frame(tmp_path, capsys):
    cam, frames, truth = _setup(tmp_path)
    out = tmp_path / "poses.jsonl"
    dbg = tmp_path / "dbg"
    rc = cli.main(["vision", "detect", "--source", str(frames), "--camera", str(tmp_path / "camera.yaml"),
                   "--dict", "DICT_4X4_50", "--marker-size", "0.10", "--out", str(out), "--debug-dir", str(dbg),
                   "--no-progress"])
    assert rc == 0
    msg = capsys.readouterr().out
    assert "1 corrupt frames skipped: f001b.png" in msg
    lines = [json.loads(s) for s in out.read_text().splitlines()]
    assert [ln["frame"] for ln in lines] == sorted(truth) + ["f999.png"]
    for ln in lines:
        assert set(ln) == {"frame", "t", "markers"} and isinstance(ln["t"], float)
    assert lines[-1]["markers"] == []
    for ln in lines[:-1]:
        (m,) = ln["markers"]
        assert set(m) == {"id", "rvec", "tvec", "reproj_px", "ambiguous", "alt"} and m["id"] == 3
        assert set(m["alt"]) == {"rvec", "tvec", "reproj_px"}
        rv, tv = truth[ln["frame"]]
        # OpenCV's convention: the marker in the camera frame, metres
        assert np.linalg.norm(np.array(m["tvec"]) - tv) < 0.01 * np.linalg.norm(tv)
        if not m["ambiguous"]:
            assert att_err_deg(m["rvec"], rv) < 2.0
    assert len(list(dbg.glob("*_axes.png"))) == len(lines)


def test_detect_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys):
    cam, frames, _ = _setup(tmp_path, n=1)
    out = tmp_path / "poses.jsonl"
    bad = tmp_path / "bad.yaml"
    bad.write_text((tmp_path / "camera.yaml").read_text().replace("distortion_coefficients", "dist"))
    base = ["vision", "detect", "--source", str(frames), "--out", str(out), "--no-progress"]
    assert cli.main(base + ["--camera", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "missing distortion_coefficients" in err and len(err.splitlines()) == 1
    assert cli.main(base + ["--camera", str(tmp_path / "camera.yaml"), "--dict", "DICT_3X3_9"]) == 2
    assert "unknown ArUco dictionary" in capsys.readouterr().err
    assert cli.main(["vision", "detect", "--source", str(tmp_path / "none"), "--camera",
                     str(tmp_path / "camera.yaml"), "--out", str(out)]) == 2
    assert "no such folder" in capsys.readouterr().err
    # a frame of another aspect ratio than the calibration
    odd = tmp_path / "odd"
    odd.mkdir()
    cv2.imwrite(str(odd / "a.png"), np.full((500, 500), 90, np.uint8))
    assert cli.main(["vision", "detect", "--source", str(odd), "--camera", str(tmp_path / "camera.yaml"),
                     "--out", str(out), "--no-progress"]) == 2
    assert "aspect ratio" in capsys.readouterr().err
    assert not out.exists() and not list(tmp_path.glob("*.part"))


def test_help_does_not_import_opencv():
    import subprocess
    import sys

    code = ("import sys, aerohook.cli as c; p = c.build_parser(); "
            "p.parse_args(['calibrate', 'camera', '--images', 'x']); p.parse_args(['vision', 'detect', '--source', "
            "'x', '--camera', 'c', '--out', 'o']); print('cv2' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "False"


def test_video_with_a_corrupt_frame(tmp_path):
    """A video frame that does not decode is skipped and counted; the others keep their index."""
    from aerohook.vision import sources

    path = tmp_path / "v.avi"
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10, (320, 240), False)
    for k in range(10):
        w.write(np.full((240, 320), 20 * k, np.uint8))
    w.release()
    b = bytearray(path.read_bytes())
    soi = [i for i in range(len(b) - 1) if b[i] == 0xFF and b[i + 1] == 0xD8]
    assert len(soi) == 10
    b[soi[4]:soi[4] + 200] = bytes(200)   # frame 4's JPEG data destroyed
    path.write_bytes(bytes(b))
    src = sources.open_source(str(path))
    frames = list(src)
    names = [f.name for f in frames]
    assert [int(f.image.mean() // 20 + 0.5) if f.image.ndim == 2 else round(f.image.mean() / 20) for f in frames] == names
    assert src.corrupt == 1 and names == [0, 1, 2, 3, 5, 6, 7, 8, 9]
