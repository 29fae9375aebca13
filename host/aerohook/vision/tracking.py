"""Tracking: search only around where the markers are predicted to be.

Each tracked marker's corners are predicted with a constant image velocity per corner. Then,
from the cheapest search to the widest:

1. edge tracking: the outer edges are fitted from the predicted outline (``edge_refine``, the
   same fit that makes the detection stream's corners, with a sampling depth of half a border
   cell: it finds the edges when the prediction is off by a few pixels), and the marker is
   read back through the fitted corners (cell means through the homography of its square,
   thresholded half-way between its darkest and brightest cells, as ArUco reads a candidate):
   the whole border must be black and the data cells must be that id's code in that
   orientation, bit for bit. A marker that passes needs no ArUco search at all;
2. window search: a marker that does not pass is looked for with ``ArucoDetector`` in a
   window around its prediction (its outline grown by ``margin`` x its size plus the
   predicted motion), with the detector's perimeter limits and a single adaptive-threshold
   window set from the predicted size;
3. a full-frame search when nothing is tracked and when a tracked marker inside the frame was
   lost by both;
4. every ``full_every`` frames a discovery search for markers entering the view: the whole
   frame, but with ArUco's own multi-scale mode (``useAruco3Detection``: thresholds and
   contours on an image scaled down so that a marker ``discover_scale`` x the smallest tracked
   one still spans ``minSideLengthCanonicalImg`` pixels, the corners then taken back to the
   full image), about a third of a full search's cost. The tracked markers keep their
   edge-tracked corners; only new ids are added.
"""
from __future__ import annotations

import numpy as np

_SUB = np.linspace(0.3, 0.7, 3)   # 3 x 3 samples over the middle of each cell


class RoiTracker:
    def __init__(self, detector, margin: float = 0.25, full_every: int = 15, min_window: int = 48,
                 edge_fit=None, discover_scale: float = 0.5) -> None:
        """``detector``: the cv2.aruco.ArucoDetector; ``edge_fit``: (gray, M x 4 x 2 corners, max_move)
        -> (corners, good) (MarkerDetector.edge_fit), None for window searches only."""
        import cv2

        self.det = detector
        self.margin = margin
        self.full_every = full_every
        self.min_window = min_window
        self.edge_fit = edge_fit
        self._prev: dict[int, np.ndarray] = {}   # id -> 4x2 corners of the last frame
        self._vel: dict[int, np.ndarray] = {}
        self._fresh: set[int] = set()            # ids whose image motion is not measured yet
        self._since_full = 0
        self.full_searches = 0
        self.discovery_searches = 0
        self.discover_scale = discover_scale
        self.roi_searches = 0
        self.edge_tracked = 0
        self.refined: np.ndarray | None = None   # which of the last detect()'s markers are edge-fitted
        # a second detector with the same dictionary and parameters for the windows
        self._params = detector.getDetectorParameters()
        self._roi_det = cv2.aruco.ArucoDetector(detector.getDictionary(), self._params)
        self._disc_params = detector.getDetectorParameters()
        self._disc_params.useAruco3Detection = True
        self._disc_det = cv2.aruco.ArucoDetector(detector.getDictionary(), self._disc_params)
        d = detector.getDictionary()
        self._bits = d.markerSize
        self._codes = {}
        self._bytes = d.bytesList
        B = self._bits + 2
        # sample points of the unit square: cells row-major, 3 x 3 samples each, homogeneous
        r, c, a, b = np.meshgrid(np.arange(B), np.arange(B), np.arange(3), np.arange(3), indexing="ij")
        self._grid = np.stack([((c + _SUB[b]) / B).ravel(), ((r + _SUB[a]) / B).ravel(), np.ones(B * B * 9)], 1)
        self._unit = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)
        cell = np.arange(B * B).reshape(B, B)
        self._border = np.ones((B, B), bool)
        self._border[1:-1, 1:-1] = False
        self._border = self._border.ravel()                    # the border cells (row-major)
        self._inner = cell[1:-1, 1:-1].ravel()                 # the data cells, row-major

    def _code(self, mid: int) -> np.ndarray:
        c = self._codes.get(mid)
        if c is None:
            import cv2

            c = self._codes[mid] = cv2.aruco.Dictionary.getBitsFromByteList(
                self._bytes[mid:mid + 1], self._bits).astype(bool).ravel()
        return c

    def _reads_as(self, gray: np.ndarray, corners: np.ndarray, ids: list[int]) -> np.ndarray:
        """Which markers (M x 4 x 2 corners, OpenCV order) read as their ids: black border, code bits."""
        import cv2

        M, B = len(corners), self._bits + 2
        H = np.stack([cv2.getPerspectiveTransform(self._unit, c.astype(np.float32)) for c in corners])
        p = np.matmul(self._grid, H.transpose(0, 2, 1))                    # M x P x 3
        xy = (p[..., :2] / p[..., 2:]).astype(np.float32).reshape(1, -1, 2)  # one row: remap's fastest layout
        v = cv2.remap(gray, xy, None, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        cells = v.reshape(M, B * B, 9).sum(2, dtype=np.int32)              # 9 x each cell's mean
        lo, hi = cells.min(1), cells.max(1)
        white = 2 * cells > (lo + hi)[:, None]
        codes = np.stack([self._code(i) for i in ids])                     # M x bits*bits
        ok = (hi - lo > 9 * 30) & ~(white & self._border).any(1) & (white[:, self._inner] == codes).all(1)
        return ok

    def _windows(self, shape, only=None) -> list[tuple[tuple[int, int, int, int], float]]:
        """(window x0, y0, x1, y1; predicted perimeter [px]) of every tracked marker (of ``only``)."""
        h, w = shape[:2]
        boxes = []
        for mid, c in self._prev.items():
            if only is not None and mid not in only:
                continue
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
        ids = None if ids is None else ids.ravel().tolist()
        return list(corners), ids, [False] * len(ids or [])

    def _max_depth(self, pred: np.ndarray) -> float:
        """Half a border cell of the largest of the M x 4 x 2 outlines [px]: how deep the widest
        edge fit samples."""
        perim = np.sqrt(((pred - pred[:, [1, 2, 3, 0]]) ** 2).sum(2)).sum(1)
        return float(perim.max()) * 0.125 / (self._bits + 2)

    def _discover(self, gray):
        """Markers anywhere in the frame, no smaller than ``discover_scale`` x the smallest tracked
        one (step 4): corners, ids."""
        self.discovery_searches += 1
        self._since_full = 0
        side = min(max(np.ptp(c[:, 0]), np.ptp(c[:, 1])) for c in self._prev.values())
        self._disc_params.minMarkerLengthRatioOriginalImg = float(
            min(max(self.discover_scale * side / max(gray.shape[:2]), 0.0), 1.0))
        self._disc_det.setDetectorParameters(self._disc_params)
        corners, ids, _ = self._disc_det.detectMarkers(gray)
        return list(corners), [] if ids is None else ids.ravel().tolist()

    def _edge_track(self, gray) -> tuple[list, list, list]:
        """Markers found by their predicted edges (step 1): corners, ids."""
        h, w = gray.shape[:2]
        ids = [i for i, c in self._prev.items() if self._inside(c + self._vel.get(i, 0.0), w, h, 8.0)]
        if not ids or self.edge_fit is None:
            return [], [], []
        pred = np.stack([self._prev[i] + self._vel.get(i, 0.0) for i in ids])
        fresh = np.array([i in self._fresh for i in ids])
        if fresh.any():
            # no motion measured yet (found by a search in the last frame): a first fit with profiles
            # half a border cell deep, as far as they can reach without crossing the next edge,
            # brings the outline near enough for the usual one
            wide, ok = self.edge_fit(gray, pred[fresh], 2.0 * self._max_depth(pred[fresh]), max_depth=np.inf)
            pred[np.flatnonzero(fresh)[ok]] = wide[ok]
        fitted, good = self.edge_fit(gray, pred, 6.0)
        if good.any():
            good[good] = self._reads_as(gray, fitted[good], [i for i, g in zip(ids, good) if g])
        keep = np.flatnonzero(good)
        self.edge_tracked += len(keep)
        return [fitted[k] for k in keep], [ids[k] for k in keep], [True] * len(keep)

    def _window_search(self, gray, only) -> tuple[list, list]:
        corners, ids = [], []
        for (x0, y0, x1, y1), perim in self._windows(gray.shape, only):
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
        return corners, ids

    def detect(self, gray: np.ndarray):
        """(corners, ids) like ``ArucoDetector.detectMarkers`` (ids as an N x 1 int array or None);
        ``self.refined`` says which markers' corners are edge-fitted already."""
        self._since_full += 1
        if not self._prev:
            corners, ids, refined = self._full(gray)
        else:
            corners, ids, refined = self._edge_track(gray)
            rest = set(self._prev) - set(ids)
            if rest:
                c, i = self._window_search(gray, rest)
                fresh = [k for k, x in enumerate(i) if x not in ids]
                corners += [c[k] for k in fresh]
                ids += [i[k] for k in fresh]
                refined += [False] * len(fresh)
            h, w = gray.shape[:2]
            lost = [i for i in set(self._prev) - set(ids) if self._inside(self._prev[i] + self._vel.get(i, 0.0), w, h)]
            if lost:  # a tracked marker vanished inside the frame: look everywhere
                corners, ids, refined = self._full(gray)
            elif self._since_full >= self.full_every:  # markers entering the view
                c, i = self._discover(gray)
                fresh = [k for k, x in enumerate(i) if x not in ids]
                corners += [c[k] for k in fresh]
                ids += [i[k] for k in fresh]
                refined += [False] * len(fresh)
        new, fresh = {}, set()
        for c, i in zip(corners, ids or []):
            c2 = np.asarray(c, np.float64).reshape(4, 2)
            old = self._prev.get(i)
            v = None if old is None else c2 - old
            # found far from its prediction (half its size): found again elsewhere, not moved
            if v is None or np.abs(v - self._vel.get(i, 0.0)).max() > 0.5 * max(np.ptp(c2[:, 0]), np.ptp(c2[:, 1])):
                v = np.zeros((4, 2))
                fresh.add(i)
            self._vel[i] = v
            new[i] = c2
        self._prev, self._fresh = new, fresh
        self._vel = {i: v for i, v in self._vel.items() if i in new}
        if not ids:
            self.refined = None
            return (), None
        self.refined = np.array(refined, bool)
        return [np.asarray(c, np.float32).reshape(1, 4, 2) for c in corners], np.array(ids, np.int32).reshape(-1, 1)
