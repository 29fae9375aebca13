"""Camera calibration from ChArUco views (thesis section 3.5.3 / 4.5: K of eq 3.95).

OpenCV's ``cv::aruco::CharucoDetector::detectBoard`` finds the markers and interpolates the
chessboard corners between them (so partly hidden boards still count, thesis Fig. 4.8c-d);
``CharucoBoard::matchImagePoints`` pairs them with the board's object points and
``cv::calibrateCamera`` (Zhang's method + Levenberg-Marquardt over K, the distortion and
every view's pose) gives K, the distortion (k1, k2, p1, p2, k3) and the RMS reprojection
error. Views with too few corners (or all on one line: no homography) are skipped and listed.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from .dictionaries import VisionError


def parse_squares(text: str) -> tuple[int, int]:
    """'7x5' -> (7, 5): squares along x and y."""
    try:
        a, b = str(text).lower().split("x")
        nx, ny = int(a), int(b)
    except ValueError:
        raise VisionError(f"--squares expects COLSxROWS like 7x5, got {text!r}") from None
    if nx < 2 or ny < 2:
        raise VisionError(f"--squares needs at least 2x2 squares, got {text!r}")
    return nx, ny


def make_board(squares: tuple[int, int], square_size: float, marker_size: float, dictionary: str):
    """The cv2.aruco.CharucoBoard of these arguments (the printed board must match them)."""
    import cv2

    from . import dictionaries

    if not (square_size > 0 and marker_size > 0):
        raise VisionError("--square-size and --marker-size must be > 0 m")
    if marker_size >= square_size:
        raise VisionError(f"--marker-size ({marker_size} m) must be smaller than --square-size ({square_size} m)")
    d = dictionaries.get(dictionary)
    n_markers = (squares[0] * squares[1]) // 2
    if n_markers > d.bytesList.shape[0]:
        raise VisionError(f"a {squares[0]}x{squares[1]} board needs {n_markers} markers; {dictionary} has "
                          f"{d.bytesList.shape[0]}")
    return cv2.aruco.CharucoBoard(squares, float(square_size), float(marker_size), d)


@dataclass
class Calibration:
    K: object
    dist: object
    rms: float
    size: tuple[int, int]
    used: list[str] = field(default_factory=list)
    per_image: dict[str, float] = field(default_factory=dict)   # RMS reprojection error [px] per view
    skipped: dict[str, str] = field(default_factory=dict)       # name -> why
    corners: list = field(default_factory=list)                 # image points of every used view


def detect_views(images: list[tuple[str, object]], board, min_corners: int = 8):
    """(name, object points, image points, image size) of every usable view; skipped: name -> why."""
    import cv2
    import numpy as np

    det = cv2.aruco.CharucoDetector(board)
    views, skipped, size = [], {}, None
    for name, img in images:
        if img is None:
            skipped[name] = "not a readable image"
            continue
        gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) if img.ndim == 3 else img
        s = (gray.shape[1], gray.shape[0])
        if size is None:
            size = s
        elif s != size:
            skipped[name] = f"size {s[0]}x{s[1]} differs from {size[0]}x{size[1]}"
            continue
        ch_corners, ch_ids, _, _ = det.detectBoard(gray)
        n = 0 if ch_ids is None else len(ch_ids)
        if n < min_corners:
            skipped[name] = f"{n} corners (< {min_corners})"
            continue
        if board.checkCharucoCornersCollinear(ch_ids):
            skipped[name] = "corners on one line"
            continue
        obj, imgp = board.matchImagePoints(ch_corners, ch_ids)
        views.append((name, np.asarray(obj, np.float64).reshape(-1, 3), np.asarray(imgp, np.float64).reshape(-1, 2)))
    return views, skipped, size


def calibrate(images: list[tuple[str, object]], board, min_corners: int = 8, min_views: int = 4) -> Calibration:
    """K, distortion and per-view errors from (name, image) pairs; VisionError with too few views."""
    import cv2
    import numpy as np

    views, skipped, size = detect_views(images, board, min_corners)
    if len(views) < min_views:
        raise VisionError(f"only {len(views)} usable ChArUco views (need {min_views}); skipped: "
                          + ", ".join(f"{k} ({v})" for k, v in skipped.items()))
    objs = [v[1].astype(np.float32) for v in views]
    imgs = [v[2].astype(np.float32) for v in views]
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-12)
    rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(objs, imgs, size, None, None, criteria=crit)
    out = Calibration(K, dist.ravel(), float(rms), size, skipped=skipped)
    for (name, obj, imgp), r, t in zip(views, rvecs, tvecs):
        uv, _ = cv2.projectPoints(obj, r, t, K, dist)
        out.per_image[name] = float(np.sqrt(np.mean(np.sum((uv.reshape(-1, 2) - imgp) ** 2, axis=1))))
        out.used.append(name)
        out.corners.append(imgp)
    return out


def coverage_plot(cal: Calibration, path: Path) -> None:
    """Where the used corners fell in the image (gaps = distortion poorly constrained there)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    w, h = cal.size
    fig, ax = plt.subplots(figsize=(7, 7 * h / w + 0.6))
    for pts, name in zip(cal.corners, cal.used):
        ax.plot(pts[:, 0], pts[:, 1], ".", ms=3, label=None)
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)
    ax.set_aspect("equal")
    ax.set_title(f"ChArUco corners of {len(cal.used)} views, rms {cal.rms:.3f} px")
    ax.set_xlabel("u [px]")
    ax.set_ylabel("v [px]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def read_images(folder: Path) -> list[tuple[str, object]]:
    """(file name, image or None if it does not decode) of every image in ``folder``, sorted."""
    import cv2

    from .sources import IMAGE_EXT

    if not folder.is_dir():
        raise VisionError(f"{folder}: no such folder")
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_EXT)
    if not files:
        raise VisionError(f"{folder}: no images")
    return [(p.name, cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)) for p in files]
