"""ArUco dictionary names (OpenCV's predefined dictionaries, cv::aruco::PredefinedDictionaryType)."""
from __future__ import annotations

DEFAULT_DICT = "DICT_4X4_50"  # small 4x4 markers, few ids: the largest cells at a given print size


class VisionError(ValueError):
    """Bad user input for the vision tools (one line, printed by the CLI with exit code 2)."""


def names() -> list[str]:
    """Every predefined dictionary name this OpenCV knows."""
    import cv2

    return sorted(n for n in dir(cv2.aruco) if n.startswith("DICT_"))


def get(name: str):
    """The cv2.aruco.Dictionary called ``name`` (e.g. DICT_4X4_50); VisionError if OpenCV has none."""
    import cv2

    code = getattr(cv2.aruco, str(name), None) if str(name).startswith("DICT_") else None
    if not isinstance(code, int):
        raise VisionError(f"unknown ArUco dictionary {name!r} (OpenCV knows e.g. DICT_4X4_50, DICT_5X5_100, "
                          f"DICT_6X6_250, DICT_APRILTAG_36h11)")
    return cv2.aruco.getPredefinedDictionary(code)
