"""ChArUco calibration recovers a known K (eq 4.8) from rendered views; the CLI contract of
`aerohook calibrate camera`, `vision board` and `vision marker`."""
from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from aerohook import cli
from aerohook.vision import calibration, camera_model, render

CAM = camera_model.thesis_camera()  # 2328 x 1748


def _board_views(n: int, rng: np.random.Generator, board, cam=CAM) -> list[tuple[str, np.ndarray]]:
    tex = board.generateImage((1400, 1000), marginSize=0, borderBits=1)
    views = []
    for k in range(n):
        d = rng.uniform(0.35, 0.6)
        tilt, az = np.radians(rng.uniform(10, 45)), rng.uniform(0, 2 * np.pi)
        eye = d * np.array([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)])
        rv, tv = render.look_at(eye, np.r_[rng.uniform(-0.08, 0.08, 2), 0.0], up=(0, 1, 0))
        rv, tv = render.compose([0, 0, rng.uniform(-0.5, 0.5)], [0, 0, 0], rv, tv)
        img = render.render(cam, [render.Plane(tex, 0.28, 0.20, rv, tv)], ss=1, noise_sigma=2.0, rng=rng,
                            background=60)
        views.append((f"view_{k:02d}.png", img))
    return views


@pytest.fixture(scope="module")
def views():
    board = calibration.make_board((7, 5), 0.04, 0.03, "DICT_4X4_50")
    return _board_views(14, np.random.default_rng(3), board)


def test_calibration_recovers_known_K(views):
    board = calibration.make_board((7, 5), 0.04, 0.03, "DICT_4X4_50")
    cal = calibration.calibrate(views, board)
    K, K0 = cal.K, CAM.k_array()
    assert len(cal.used) == len(views)
    assert abs(K[0, 0] / K0[0, 0] - 1) < 0.005 and abs(K[1, 1] / K0[1, 1] - 1) < 0.005
    assert abs(K[0, 2] - K0[0, 2]) < 2.0 and abs(K[1, 2] - K0[1, 2]) < 2.0
    assert cal.rms < 0.5
    assert cal.size == CAM.size


def test_calibrate_camera_cli(views, tmp_path, capsys):
    folder = tmp_path / "imgs"
    folder.mkdir()
    for name, img in views:
        cv2.imwrite(str(folder / name), img)
    (folder / "blank.png").write_bytes(cv2.imencode(".png", np.full((1748, 2328), 128, np.uint8))[1].tobytes())
    (folder / "torn.png").write_bytes(b"\x89PNG\r\n\x1a\n not really")
    out = tmp_path / "camera.yaml"
    rc = cli.main(["calibrate", "camera", "--images", str(folder), "--squares", "7x5", "--square-size", "0.04",
                   "--marker-size", "0.03", "--dict", "DICT_4X4_50", "--out", str(out), "--json"])
    assert rc == 0
    res = json.loads(capsys.readouterr().out)
    assert set(res["skipped"]) == {"blank.png", "torn.png"} and len(res["per_image"]) == len(views)
    model = camera_model.load(out)  # the FileStorage fields exactly
    assert abs(model.K[0][0] / CAM.K[0][0] - 1) < 0.005 and model.size == (2328, 1748) and model.rms < 0.5
    assert (tmp_path / "camera_coverage.png").stat().st_size > 1000


def test_calibrate_camera_bad_input(tmp_path, capsys):
    folder = tmp_path / "few"
    folder.mkdir()
    cv2.imwrite(str(folder / "a.png"), np.full((100, 100), 200, np.uint8))
    out = tmp_path / "camera.yaml"
    rc = cli.main(["calibrate", "camera", "--images", str(folder), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "usable ChArUco views" in err and len(err.strip().splitlines()) == 1 and not out.exists()
    rc = cli.main(["calibrate", "camera", "--images", str(folder), "--dict", "DICT_NOPE", "--out", str(out)])
    assert rc == 2 and "unknown ArUco dictionary" in capsys.readouterr().err
    rc = cli.main(["calibrate", "camera", "--images", str(folder), "--squares", "7by5", "--out", str(out)])
    assert rc == 2 and "--squares" in capsys.readouterr().err


def test_printed_board_and_marker_have_the_right_size(tmp_path, capsys):
    from PIL import Image

    from aerohook.vision import dictionaries

    b = tmp_path / "board.png"
    assert cli.main(["vision", "board", "--out", str(b), "--squares", "7x5", "--square-size", "0.04",
                     "--marker-size", "0.03", "--dpi", "200"]) == 0
    im = Image.open(b)
    assert tuple(round(v) for v in im.info["dpi"]) == (200, 200)
    assert im.size == (round((0.28 + 0.02) / 0.0254 * 200), round((0.20 + 0.02) / 0.0254 * 200))
    # the printed board is the one the calibration expects: its own image calibrates nothing but detects fully
    board = calibration.make_board((7, 5), 0.04, 0.03, "DICT_4X4_50")
    corners, ids, _, _ = cv2.aruco.CharucoDetector(board).detectBoard(np.asarray(im))
    assert ids is not None and len(ids) == 6 * 4
    m = tmp_path / "m.png"
    assert cli.main(["vision", "marker", "--out", str(m), "--id", "7", "--size", "0.10", "--dpi", "300"]) == 0
    img = np.asarray(Image.open(m))
    side = round(0.10 / 0.0254 * 300)
    assert img.shape[0] == side + 2 * round(0.025 / 0.0254 * 300)
    c, i, _ = cv2.aruco.ArucoDetector(dictionaries.get("DICT_4X4_50")).detectMarkers(img)
    assert i is not None and i.ravel().tolist() == [7]
    edge = np.linalg.norm(c[0][0][0] - c[0][0][1])
    assert abs(edge - side) < 2.0
    assert cli.main(["vision", "marker", "--out", str(m), "--id", "50"]) == 2
    assert "not in DICT_4X4_50" in capsys.readouterr().err
