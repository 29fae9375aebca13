"""Printable targets: the ChArUco calibration board and single markers, PNG at a given DPI (the
pHYs chunk carries the DPI so a print dialog at 100 % scale gives the right size)."""
from __future__ import annotations

from pathlib import Path

from .dictionaries import VisionError

INCH = 0.0254


def _px(metres: float, dpi: int) -> int:
    return int(round(metres / INCH * dpi))


def _save(img, path: Path, dpi: int) -> None:
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(img).save(str(path), dpi=(dpi, dpi))


def board_png(path: Path, squares: tuple[int, int], square_size: float, marker_size: float, dictionary: str,
              dpi: int = 300, margin: float = 0.01) -> tuple[int, int]:
    """The ChArUco board of these arguments (as ``calibrate camera`` expects it) with a white margin
    [m]; returns the image size in pixels."""
    from . import calibration

    if dpi < 50 or dpi > 2400:
        raise VisionError(f"--dpi must be in 50..2400, got {dpi}")
    board = calibration.make_board(squares, square_size, marker_size, dictionary)
    w, h = _px(squares[0] * square_size + 2 * margin, dpi), _px(squares[1] * square_size + 2 * margin, dpi)
    img = board.generateImage((w, h), marginSize=_px(margin, dpi), borderBits=1)
    _save(img, path, dpi)
    return w, h


def marker_png(path: Path, dictionary: str, marker_id: int, size: float, dpi: int = 300,
               quiet_zone: float = 0.25) -> tuple[int, int]:
    """One marker of side ``size`` [m] (outer black border) with a white quiet zone of ``quiet_zone``
    x its side around it (the detector needs contrast outside the border)."""
    import cv2

    from . import dictionaries

    d = dictionaries.get(dictionary)
    n = d.bytesList.shape[0]
    if not 0 <= marker_id < n:
        raise VisionError(f"marker id {marker_id} not in {dictionary} (0..{n - 1})")
    if dpi < 50 or dpi > 2400:
        raise VisionError(f"--dpi must be in 50..2400, got {dpi}")
    side = _px(size, dpi)
    if side < d.markerSize + 2:
        raise VisionError(f"{size} m at {dpi} dpi is {side} px: fewer than one pixel per cell")
    img = cv2.aruco.generateImageMarker(d, int(marker_id), side, borderBits=1)
    pad = _px(size * quiet_zone, dpi)
    img = cv2.copyMakeBorder(img, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)
    _save(img, path, dpi)
    return img.shape[1], img.shape[0]
