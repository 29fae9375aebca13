"""Marker detection and pose (thesis ch. 5.1) made trustworthy.

Detection: OpenCV's ``cv::aruco::ArucoDetector``, then sub-pixel corners made from the four
outer edges (``edge_refine``: ArUco's ``CORNER_REFINE_SUBPIX``, ``cornerSubPix`` on each corner,
pulls an L corner inwards, so the detector runs without it and only a marker whose edge fit
fails gets ``cornerSubPix`` corners; with ``edge_refine=False`` ArUco's own step is used). Pose: IPPE
as ``cv::solvePnPGeneric`` with ``SOLVEPNP_IPPE_SQUARE`` computes it (Collins & Bartoli, "Infinitesimal
Plane-based Pose Estimation", IJCV 2014; compiled here, csrc/ah_vis_ippe.c, all markers of a frame in
one call: OpenCV's call costs about 60 us per marker straight after detectMarkers), which returns BOTH poses of a square: a planar target seen from
far away or nearly frontally has two poses that reproject almost alike, mirror images
about the line of sight; picking the first blindly is how the thesis's marker z axis
flipped (ch. 6.5). Here:

- both solutions are kept; when the worse reprojects within ``ambiguity_ratio`` x the
  better + ``ambiguity_margin_px`` the marker is *ambiguous* and the alternative is reported;
- with a prior attitude of the marker in the camera (the vehicle's attitude from telemetry,
  or the last unambiguous frame) the solution that agrees with it is chosen, and the
  marker is unambiguous only when the prior separates the two clearly;
- a marker whose best solution reprojects worse than ``max_reproj_px`` (motion blur, a
  partly hidden or bent marker: the four corners are not a square's image) is rejected.

Corners and object points follow OpenCV's marker convention (top-left, top-right,
bottom-right, bottom-left at (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2)).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from . import _vis, dictionaries, edge_refine
from .camera_model import CameraModel


@dataclass
class Solution:
    rvec: np.ndarray
    tvec: np.ndarray
    reproj_px: float  # RMS distance of the four corners [px]

    def as_json(self) -> dict:
        return {"rvec": [float(v) for v in self.rvec], "tvec": [float(v) for v in self.tvec],
                "reproj_px": float(self.reproj_px)}


@dataclass
class Marker:
    id: int
    size: float
    corners: np.ndarray          # 4 x 2 [px]
    best: Solution               # the chosen pose (rvec, tvec: marker in the camera frame)
    alt: Solution | None         # the other IPPE solution
    ambiguous: bool
    by_prior: bool = False       # the prior attitude made the choice

    def as_json(self) -> dict:
        d = {"id": int(self.id), **self.best.as_json(), "ambiguous": bool(self.ambiguous)}
        d["alt"] = self.alt.as_json() if self.alt is not None else None
        return d


@dataclass
class Detection:
    markers: list[Marker] = field(default_factory=list)
    rejected: list[tuple[int, float]] = field(default_factory=list)   # (id, best reprojection error)
    raw_ids: list[int] = field(default_factory=list)


def square_points(size: float) -> np.ndarray:
    """Object points of a marker of side ``size`` in its own frame (the order IPPE_SQUARE requires)."""
    h = size / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]], np.float64)


def rotation_angle(R_a: np.ndarray, R_b: np.ndarray) -> float:
    """Angle of R_a^T R_b [rad]."""
    c = (float(np.vdot(R_a, R_b)) - 1.0) / 2.0   # trace(R_a^T R_b) = sum of the elementwise products
    return math.acos(max(-1.0, min(1.0, c)))


SUBPIX_WIN = 4                # cornerSubPix half window [px], iterations, accuracy [px]
SUBPIX_ITER, SUBPIX_EPS = 50, 0.01


def detector_parameters(refine: bool = True):
    """ArUco's parameters with (``refine``) or without its ``cornerSubPix`` step."""
    p = cv2.aruco.DetectorParameters()
    if refine:
        p.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        p.cornerRefinementWinSize = SUBPIX_WIN
        p.cornerRefinementMaxIterations = SUBPIX_ITER
        p.cornerRefinementMinAccuracy = SUBPIX_EPS
    else:
        p.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_NONE
    return p


_NO_PRIOR = np.zeros((3, 3))
_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, SUBPIX_ITER, SUBPIX_EPS)


def _arrays(camera: CameraModel) -> tuple[np.ndarray, np.ndarray]:
    """(K, distortion) as the compiled pose code takes them; VisionError for a model it does not have."""
    K, d = camera.k_array(), np.ascontiguousarray(camera.dist_array().ravel())
    if d.size == 14 and (d[12] != 0.0 or d[13] != 0.0):
        raise dictionaries.VisionError("the tilted-sensor distortion terms (tauX, tauY) are not supported "
                                       "by the marker pose; calibrate with 4, 5, 8 or 12 coefficients")
    return K, d


class MarkerDetector:
    """ArucoDetector + IPPE pose for one camera at one frame size."""

    def __init__(self, camera: CameraModel, dictionary: str = dictionaries.DEFAULT_DICT, marker_size: float = 0.10,
                 sizes: dict[int, float] | None = None, max_reproj_px: float = 1.5,
                 ambiguity_ratio: float = 2.0, ambiguity_margin_px: float = 0.5, prior_tol_deg: float = 15.0,
                 harmless_deg: float = 4.0,
                 refine: bool = True, edge_refine: bool = True) -> None:
        if not (marker_size > 0 and math.isfinite(marker_size)):
            raise dictionaries.VisionError(f"marker size must be > 0 m, got {marker_size!r}")
        self.camera = camera
        self.dict_name = dictionary
        self.dictionary = dictionaries.get(dictionary)
        self._refine = refine
        self.marker_size = float(marker_size)
        self.sizes = dict(sizes or {})
        self.max_reproj_px = max_reproj_px
        self.ambiguity_ratio = ambiguity_ratio
        self.ambiguity_margin_px = ambiguity_margin_px
        self.prior_tol = math.radians(prior_tol_deg)
        self.harmless = math.radians(harmless_deg)
        self._K, self._d = _arrays(camera)
        self._bits = self.dictionary.markerSize
        self.edge_refine = edge_refine and refine   # builds self.detector

    @property
    def edge_refine(self) -> bool:
        return self._edge_refine

    @edge_refine.setter
    def edge_refine(self, on: bool) -> None:
        """Corners from the edge fit (ArUco without its cornerSubPix step) or from ArUco's own step."""
        self._edge_refine = bool(on)
        self.detector = cv2.aruco.ArucoDetector(self.dictionary, detector_parameters(self._refine and not on))

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(K, distortion) of the camera as numpy arrays (made once per camera; do not modify)."""
        return self._K, self._d

    def set_camera(self, camera: CameraModel) -> None:
        self._K, self._d = _arrays(camera)
        self.camera = camera

    def detect_raw(self, gray: np.ndarray):
        """(corners, ids) of ``ArucoDetector.detectMarkers`` (contour corners when the edge fit follows)."""
        corners, ids, _ = self.detector.detectMarkers(gray)
        return corners, ids

    def solve(self, marker_id: int, corners: np.ndarray, prior_R: np.ndarray | None = None,
              prior_tol: float | None = None) -> tuple[Marker, bool]:
        """The pose of one detected marker and whether it passes the reprojection check; ``prior_tol``
        [rad] how far the prior may be off (default: the detector's)."""
        (m, ok), = self.solve_all([int(marker_id)], np.asarray(corners, np.float64).reshape(1, 4, 2),
                                  [prior_R], prior_tol)
        return m, ok

    def solve_all(self, ids: list[int], corners: np.ndarray, priors: list, prior_tol: float | None = None
                  ) -> list[tuple[Marker, bool]]:
        """(Marker, passes the reprojection check) of every marker of a frame: ``corners`` M x 4 x 2,
        ``priors`` the expected R (marker -> camera) of each, or None. Both IPPE poses of each marker
        (as ``cv2.solvePnPGeneric(SOLVEPNP_IPPE_SQUARE)`` gives them), which to report, the ambiguity,
        the prior's choice and the reprojection check, for all markers in one compiled call
        (csrc/ah_vis_ippe.c, ah_vis_pose.c)."""
        has_l = [R is not None for R in priors]
        P = np.array([R if h else _NO_PRIOR for R, h in zip(priors, has_l)], np.float64).reshape(-1, 3, 3)
        has = np.array(has_l, bool)
        sizes = [self.sizes.get(i, self.marker_size) for i in ids]
        tol = self.prior_tol if prior_tol is None else prior_tol
        out, flags = _vis.marker_poses(corners, np.array(sizes), self._K, self._d, P, has, tol, self.ambiguity_ratio,
                                       self.ambiguity_margin_px, self.harmless, self.max_reproj_px)
        res = []
        errs = out[:, :, 6].tolist()
        for k, (nv, amb, by_prior, ok) in enumerate(flags.tolist()):
            best = Solution(out[k, 0, :3], out[k, 0, 3:6], errs[k][0])
            alt = Solution(out[k, 1, :3], out[k, 1, 3:6], errs[k][1]) if nv == 2 else None
            res.append((Marker(ids[k], sizes[k], corners[k], best, alt, bool(amb), bool(by_prior)), bool(ok)))
        return res

    def edge_fit(self, gray: np.ndarray, corners: np.ndarray, max_move: float = 2.0,
                 max_depth: float = 6.0) -> tuple[np.ndarray, np.ndarray]:
        """(corners, good) of the edge fit alone from M x 4 x 2 starting corners (edge_refine.refine)."""
        return edge_refine.refine(gray, corners, self._K, self._d, self._bits, max_move=max_move, max_depth=max_depth)

    def refine_corners(self, gray: np.ndarray, corners) -> np.ndarray:
        """M x 4 x 2 sub-pixel corners of ArUco's contour corners: the edge fit, ``cornerSubPix`` (as
        ArUco's own step) for a marker whose edges do not fit."""
        c = np.array(corners, np.float64).reshape(-1, 4, 2)   # ArUco's tuple of 1 x 4 x 2 float32 arrays
        out, good = edge_refine.refine(gray, c, self._K, self._d, self._bits)
        if not good.all():
            bad = ~good
            pts = c[bad].reshape(-1, 1, 2).astype(np.float32)
            cv2.cornerSubPix(gray, pts, (SUBPIX_WIN, SUBPIX_WIN), (-1, -1), _SUBPIX_CRITERIA)
            out[bad] = pts.reshape(-1, 4, 2)
        return out

    def process(self, gray: np.ndarray, priors: dict[int, np.ndarray] | None = None,
                corners_ids=None, prior_tol: float | None = None, refined: np.ndarray | None = None) -> Detection:
        """Every marker of one frame; ``priors`` the expected R (marker -> camera) by id; ``corners_ids``
        a detection made elsewhere (the tracker), ``refined`` which of its markers' corners are
        edge-fitted already."""
        if gray.ndim == 3:
            gray = cv2.cvtColor(gray, cv2.COLOR_BGR2GRAY)
        corners, ids = corners_ids if corners_ids is not None else self.detect_raw(gray)
        out = Detection()
        if ids is None or len(ids) == 0:
            return out
        if self.edge_refine:  # cornerSubPix's inward pull on L corners removed (edge_refine.py)
            if refined is None or not np.any(refined):
                corners = self.refine_corners(gray, corners)
            elif not np.all(refined):
                c = np.array(corners, np.float64).reshape(-1, 4, 2)
                todo = ~np.asarray(refined, bool)
                c[todo] = self.refine_corners(gray, c[todo])
                corners = c
        idl = np.asarray(ids).ravel().tolist()
        out.raw_ids = idl
        c = corners if isinstance(corners, np.ndarray) and corners.dtype == np.float64 else \
            np.array(corners, np.float64)
        pri = priors or {}
        for m, ok in self.solve_all(idl, c.reshape(-1, 4, 2), [pri.get(i) for i in idl], prior_tol):
            if ok:
                out.markers.append(m)
            else:
                out.rejected.append((m.id, m.best.reproj_px))
        return out


def draw(image: np.ndarray, det: Detection, camera: CameraModel) -> np.ndarray:
    """A BGR copy of ``image`` with the markers' outlines and axes (x red, y green, z blue;
    ambiguous markers with their alternative's axes thinner)."""
    out = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR) if image.ndim == 2 else image.copy()
    K, d = camera.k_array(), camera.dist_array()
    if det.markers:
        cv2.aruco.drawDetectedMarkers(out, [m.corners.reshape(1, 4, 2).astype(np.float32) for m in det.markers],
                                      np.array([[m.id] for m in det.markers], np.int32))
    for m in det.markers:
        cv2.drawFrameAxes(out, K, d, m.best.rvec, m.best.tvec, m.size * 0.75, 3)
        if m.ambiguous and m.alt is not None:
            cv2.drawFrameAxes(out, K, d, m.alt.rvec, m.alt.tvec, m.size * 0.5, 1)
    return out
