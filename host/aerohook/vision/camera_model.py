"""Camera intrinsics: the calibration matrix K (thesis eq 3.95, values eq 4.8), OpenCV's
distortion model and the camera.yaml file that ``aerohook calibrate camera`` writes.

camera.yaml is an OpenCV FileStorage YAML (cv::FileStorage) with exactly these nodes:
``camera_matrix`` (3x3), ``distortion_coefficients`` (1xN, N in 4, 5, 8, 12, 14: OpenCV's
(k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, tx, ty]]]]) order), ``image_width``,
``image_height`` and ``rms`` (the calibration's reprojection error [px]).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from .dictionaries import VisionError

# IMX519 at the thesis's calibration resolution (section 4.5)
THESIS_SIZE = (2328, 1748)
# K of eq 4.8 (the thesis prints no distortion; these are an engineering estimate of the IMX519's
# M12 lens, mild barrel, kept in params.toml [camera] distortion)
THESIS_K = ((1764.6, 0.0, 1182.5), (0.0, 1764.6, 895.71), (0.0, 0.0, 1.0))
FIELDS = ("camera_matrix", "distortion_coefficients", "image_width", "image_height", "rms")


@dataclass
class CameraModel:
    """Pinhole camera with OpenCV distortion at one image size."""

    K: list[list[float]]
    dist: list[float]
    width: int
    height: int
    rms: float = float("nan")
    extra: dict = field(default_factory=dict)

    def k_array(self):
        import numpy as np

        return np.array(self.K, dtype=np.float64).reshape(3, 3)

    def dist_array(self):
        import numpy as np

        return np.array(self.dist, dtype=np.float64).reshape(1, -1)

    @property
    def size(self) -> tuple[int, int]:
        return self.width, self.height

    def scaled(self, width: int, height: int) -> "CameraModel":
        """The same lens at another resolution of the same sensor area (binned / resized
        stream): f and the principal point scale; pixel centres map as (u + 0.5) s - 0.5."""
        sx, sy = width / self.width, height / self.height
        K = [list(r) for r in self.K]
        K[0][0] *= sx
        K[0][1] *= sx
        K[1][1] *= sy
        K[0][2] = (K[0][2] + 0.5) * sx - 0.5
        K[1][2] = (K[1][2] + 0.5) * sy - 0.5
        return CameraModel(K, list(self.dist), int(width), int(height), self.rms)


def thesis_camera(width: int | None = None, height: int | None = None) -> CameraModel:
    """The thesis camera (K of eq 4.8, params.toml [camera] distortion), optionally at another size."""
    from .. import params

    cam = params.default().to_dict().get("camera", {})
    dist = [float(v) for v in cam.get("distortion", [0.0] * 5)]
    size = cam.get("image_size", list(THESIS_SIZE))
    K = [[float(v) for v in row] for row in cam.get("K", THESIS_K)]
    m = CameraModel(K, dist, int(size[0]), int(size[1]))
    if width is not None and height is not None and (width, height) != m.size:
        m = m.scaled(width, height)
    return m


def save(model: CameraModel, path: str | Path) -> None:
    """Write camera.yaml as OpenCV FileStorage (readable by cv::FileStorage in C++ too)."""
    import cv2

    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    if not fs.isOpened():
        raise VisionError(f"cannot write {path}")
    fs.write("camera_matrix", model.k_array())
    fs.write("distortion_coefficients", model.dist_array())
    fs.write("image_width", int(model.width))
    fs.write("image_height", int(model.height))
    fs.write("rms", float(model.rms))
    for k, v in model.extra.items():
        fs.write(k, v)
    fs.release()


def load(path: str | Path) -> CameraModel:
    """Read camera.yaml; VisionError (one line) for a missing file, a missing field or bad values."""
    import cv2
    import numpy as np

    p = Path(path)
    if not p.is_file():
        raise VisionError(f"{path}: no such camera file")
    try:
        fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_READ)
    except (cv2.error, SystemError) as e:  # the Python binding wraps a parse error in a SystemError
        why = str(e.__cause__ or e).strip().splitlines()[-1].split(": ")[-1]
        raise VisionError(f"{path}: not an OpenCV FileStorage file ({why})") from None
    if not fs.isOpened():
        raise VisionError(f"{path}: not an OpenCV FileStorage file")
    try:
        missing = [n for n in FIELDS if fs.getNode(n).empty()]
        if missing:
            raise VisionError(f"{path}: missing {', '.join(missing)} (needs {', '.join(FIELDS)})")
        K = fs.getNode("camera_matrix").mat()
        d = fs.getNode("distortion_coefficients").mat()
        w, h = fs.getNode("image_width").real(), fs.getNode("image_height").real()
        rms = fs.getNode("rms").real()
    finally:
        fs.release()
    if K is None or K.shape != (3, 3) or not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0 \
            or K[2, 2] != 1.0 or K[1, 0] != 0 or K[2, 0] != 0 or K[2, 1] != 0:
        raise VisionError(f"{path}: camera_matrix must be a finite 3x3 [[fx, s, cx], [0, fy, cy], [0, 0, 1]]")
    if d is None or d.size not in (4, 5, 8, 12, 14) or not np.all(np.isfinite(d)):
        raise VisionError(f"{path}: distortion_coefficients must be 4, 5, 8, 12 or 14 finite numbers")
    if not (w >= 1 and h >= 1 and w == int(w) and h == int(h)):
        raise VisionError(f"{path}: image_width and image_height must be positive integers")
    if not (math.isfinite(rms) and rms >= 0):
        raise VisionError(f"{path}: rms must be a finite number >= 0")
    return CameraModel(K.tolist(), d.ravel().tolist(), int(w), int(h), float(rms))


def for_frame(model: CameraModel, width: int, height: int) -> CameraModel:
    """The model for frames of ``width`` x ``height``: itself, or scaled when the aspect ratio is the
    same (a binned detection stream); VisionError otherwise."""
    if (width, height) == model.size:
        return model
    if abs(width / model.width - height / model.height) > 0.01:
        raise VisionError(f"frame is {width}x{height} but the camera was calibrated at "
                          f"{model.width}x{model.height} (another aspect ratio)")
    return model.scaled(width, height)
