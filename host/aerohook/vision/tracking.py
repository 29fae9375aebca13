"""Region-of-interest tracking: search only around where the markers are predicted to be.

The ArUco detector's cost is mostly the adaptive thresholding and contour search over the
whole frame; a marker tracked from the previous frames is looked for in a window around its
predicted corners (constant image velocity of each corner, window = the marker's outline
grown by ``margin`` x its size plus the predicted motion), with the detector's perimeter
limits and a single adaptive-threshold window set from the predicted marker size. Overlapping windows are searched each (a union of two
neighbours is mostly empty floor); a marker found twice is kept once.
A full-frame search runs when nothing is tracked, when a tracked marker was lost, and every
``full_every`` frames (markers entering the view).
"""
from __future__ import annotations

import numpy as np


class RoiTracker:
    def __init__(self, detector, margin: float = 0.25, full_every: int = 15, min_window: int = 48) -> None:
        self.det = detector          # cv2.aruco.ArucoDetector
        self.margin = margin
        self.full_every = full_every
        self.min_window = min_window
        self._prev: dict[int, np.ndarray] = {}   # id -> 4x2 corners of the last frame
        self._vel: dict[int, np.ndarray] = {}
        self._since_full = 0
        self.full_searches = 0
        self.roi_searches = 0
        import cv2

        # a second detector with the same dictionary and parameters for the windows
        self._params = detector.getDetectorParameters()
        self._roi_det = cv2.aruco.ArucoDetector(detector.getDictionary(), self._params)
        self._bits = detector.getDictionary().markerSize

    def _windows(self, shape) -> list[tuple[tuple[int, int, int, int], float]]:
        """(window x0, y0, x1, y1; predicted perimeter [px]) of every tracked marker."""
        h, w = shape[:2]
        boxes = []
        for mid, c in self._prev.items():
            pred = c + self._vel.get(mid, 0.0)
            side = max(np.ptp(pred[:, 0]), np.ptp(pred[:, 1]), 1.0)
            # the quiet zone around the border must be in the window, plus twice the predicted motion
            grow = self.margin * side + 2.0 * np.abs(self._vel.get(mid, np.zeros((4, 2)))).max() + 8.0
            x0, y0 = pred.min(0) - grow
            x1, y1 = pred.max(0) + grow
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            hx, hy = max((x1 - x0) / 2, self.min_window / 2), max((y1 - y0) / 2, self.min_window / 2)
            box = (int(max(cx - hx, 0)), int(max(cy - hy, 0)), int(min(cx + hx, w)), int(min(cy + hy, h)))
            perim = float(np.sum(np.linalg.norm(pred - np.roll(pred, 1, axis=0), axis=1)))
            boxes.append((box, perim))
        return [(b, p) for b, p in boxes if b[2] - b[0] > 8 and b[3] - b[1] > 8]

    @staticmethod
    def _inside(c: np.ndarray, w: int, h: int, border: float = 4.0) -> bool:
        return bool(c[:, 0].min() > border and c[:, 1].min() > border and c[:, 0].max() < w - border
                    and c[:, 1].max() < h - border)

    def _full(self, gray):
        self.full_searches += 1
        self._since_full = 0
        corners, ids, _ = self.det.detectMarkers(gray)
        return list(corners), (None if ids is None else ids.ravel().tolist())

    def detect(self, gray: np.ndarray):
        """(corners, ids) like ``ArucoDetector.detectMarkers`` (ids as an N x 1 int array or None)."""
        self._since_full += 1
        if not self._prev or self._since_full >= self.full_every:
            corners, ids = self._full(gray)
        else:
            corners, ids = [], []
            for (x0, y0, x1, y1), perim in self._windows(gray.shape):
                self.roi_searches += 1
                # the detector's perimeter limits are relative to the image: in a window they must be
                # set from the predicted marker, else every speck of noise is a candidate
                side = max(x1 - x0, y1 - y0)
                self._params.minMarkerPerimeterRate = 0.5 * perim / side
                self._params.maxMarkerPerimeterRate = 2.0 * perim / side
                # one adaptive-threshold window of about a cell instead of the full search's range of
                # sizes (3 thresholded images): the marker's scale is known here
                cell = perim / 4.0 / (self._bits + 2)
                win = int(min(max(cell, 3.0), 23.0)) | 1
                self._params.adaptiveThreshWinSizeMin = self._params.adaptiveThreshWinSizeMax = win
                self._roi_det.setDetectorParameters(self._params)
                c, i, _ = self._roi_det.detectMarkers(np.ascontiguousarray(gray[y0:y1, x0:x1]))
                if i is None:
                    continue
                for cc, ii in zip(c, i.ravel()):
                    if ii in ids:
                        continue
                    corners.append(cc + np.array([x0, y0], np.float32))
                    ids.append(int(ii))
            h, w = gray.shape[:2]
            lost = [i for i in set(self._prev) - set(ids) if self._inside(self._prev[i] + self._vel.get(i, 0.0), w, h)]
            if lost:  # a tracked marker vanished inside the frame: look everywhere
                corners, ids = self._full(gray)
        new = {}
        for c, i in zip(corners, ids or []):
            c2 = np.asarray(c, np.float64).reshape(4, 2)
            if i in self._prev:
                self._vel[i] = c2 - self._prev[i]
            else:
                self._vel[i] = np.zeros((4, 2))
            new[i] = c2
        self._prev = new
        self._vel = {i: v for i, v in self._vel.items() if i in new}
        if not ids:
            return (), None
        return [np.asarray(c, np.float32).reshape(1, 4, 2) for c in corners], np.array(ids, np.int32).reshape(-1, 1)
