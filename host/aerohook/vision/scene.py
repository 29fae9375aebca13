"""What the vehicle's camera sees of a marker map: the ground markers (in {W}) and the pallet's
markers (in the pallet frame, placed by the pallet's pose), as planes for ``render``."""
from __future__ import annotations

import cv2
import numpy as np

from . import dictionaries, render
from .camera_model import CameraModel
from .marker_map import MarkerMap, transform
from .vehicle_pose import Extrinsic


def camera_from_body(p_W: np.ndarray, R_WB: np.ndarray, ext: Extrinsic) -> tuple[np.ndarray, np.ndarray]:
    """(R_CW, t_CW) of the camera for a body pose (T_CW = (T_WB T_BC)^-1)."""
    R_WC = R_WB @ ext.R_BC
    p_WC = p_W + R_WB @ ext.p_B
    return R_WC.T, -R_WC.T @ p_WC


class Scene:
    def __init__(self, mmap: MarkerMap, pallet_pose: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        self.map = mmap
        self.dict = dictionaries.get(mmap.dictionary)
        self.pallet_pose = pallet_pose   # (p_WP, R_WP); None: the pallet is not in the scene
        self._tex = {m.id: render.marker_texture(self.dict, m.id) for m in mmap.markers.values()}

    def marker_world_poses(self) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        out = {}
        for m in self.map.markers.values():
            R, t = transform(m)
            if m.pallet:
                if self.pallet_pose is None:
                    continue
                p_WP, R_WP = self.pallet_pose
                R, t = R_WP @ R, p_WP + R_WP @ t
            out[m.id] = (R, t)
        return out

    def planes(self, R_CW: np.ndarray, t_CW: np.ndarray) -> list[render.Plane]:
        planes = []
        for mid, (R_WM, t_WM) in self.marker_world_poses().items():
            tex, ratio = self._tex[mid]
            size = self.map.markers[mid].size
            R_CM = R_CW @ R_WM
            rvec, _ = cv2.Rodrigues(R_CM)
            planes.append(render.Plane(tex, size * ratio, size * ratio, rvec.ravel(), R_CW @ t_WM + t_CW))
        return planes

    def view(self, cam: CameraModel, p_W, R_WB, ext: Extrinsic, **kw) -> np.ndarray:
        """One frame from the body pose (p_W, R_WB)."""
        R_CW, t_CW = camera_from_body(np.asarray(p_W, float), np.asarray(R_WB, float), ext)
        return render.render(cam, self.planes(R_CW, t_CW), **kw)

    def view_blurred(self, cam: CameraModel, poses: list[tuple[np.ndarray, np.ndarray]], ext: Extrinsic,
                     **kw) -> np.ndarray:
        """Exposure blur: the mean of the views from the body poses along the exposure."""
        sets = []
        for p_W, R_WB in poses:
            R_CW, t_CW = camera_from_body(np.asarray(p_W, float), np.asarray(R_WB, float), ext)
            sets.append(self.planes(R_CW, t_CW))
        return render.render_blurred(cam, sets, **kw)
