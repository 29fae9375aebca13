"""Renderer of planar textures (ArUco markers, ChArUco boards) through a distorted pinhole camera,
for the tests and the camera-in-the-loop simulation.

Inverse mapping, exact for a plane: every output pixel (its centre, or ``ss`` x ``ss``
sub-pixel samples averaged = box filter of the sensor pixel) is undistorted with OpenCV's
``undistortPoints`` (the inverse of the distortion model of ``projectPoints``), giving the
ray x_n = (x, y, 1) in the camera frame; the ray meets the plane Z_M = 0 of a texture at
pose (R, t) where (X, Y, 1) ~ [r1 r2 t]^-1 x_n (the plane homography of Hartley & Zisserman
ch. 8.1 with K = I); the texture is sampled there with ``cv2.remap``. Only the pixels inside
the projected outline of each plane are computed, so small markers in a large frame are cheap.

Pose convention = OpenCV's: X_C = R(rvec) X_M + tvec, camera x right, y down, z forward;
marker x right, y up, z out of the printed face.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .camera_model import CameraModel


@dataclass
class Plane:
    """A texture (uint8 gray image) spanning ``width`` x ``height`` metres of its plane, centred
    on the plane's origin, texture row 0 at +Y (top), column 0 at -X (left)."""

    texture: np.ndarray
    width: float
    height: float
    rvec: np.ndarray
    tvec: np.ndarray


def marker_texture(dictionary, marker_id: int, quiet_zone: float = 0.25, cell_px: int = 24) -> tuple[np.ndarray, float]:
    """A marker image with a white quiet zone (``quiet_zone`` x the marker side on each side)
    and the ratio (total side / marker side) so the caller can size the plane."""
    n = dictionary.markerSize + 2  # bits + black border (borderBits = 1)
    side = n * cell_px
    img = cv2.aruco.generateImageMarker(dictionary, int(marker_id), side, borderBits=1)
    pad = int(round(quiet_zone * side))
    img = cv2.copyMakeBorder(img, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)
    return img, img.shape[0] / side


def marker_plane(dictionary, marker_id: int, size: float, rvec, tvec, quiet_zone: float = 0.25) -> Plane:
    """The plane of one marker of side ``size`` [m] (black border to black border) at pose (rvec, tvec)."""
    tex, ratio = marker_texture(dictionary, marker_id, quiet_zone)
    return Plane(tex, size * ratio, size * ratio, np.asarray(rvec, float).reshape(3), np.asarray(tvec, float).reshape(3))


def _outline(plane: Plane, cam: CameraModel, pad: int) -> tuple[int, int, int, int] | None:
    """Pixel bounding box of the plane's projection (edges sampled, distortion bends them); None if
    behind the camera or outside the frame."""
    R, _ = cv2.Rodrigues(plane.rvec)
    s = np.linspace(-0.5, 0.5, 9)
    edge = np.concatenate([np.stack([s, np.full_like(s, v)], 1) for v in (-0.5, 0.5)] +
                          [np.stack([np.full_like(s, v), s], 1) for v in (-0.5, 0.5)])
    pts = np.column_stack([edge[:, 0] * plane.width, edge[:, 1] * plane.height, np.zeros(len(edge))])
    z = (pts @ R.T + plane.tvec)[:, 2]
    if np.any(z <= 1e-3):
        return None  # a plane crossing the image plane is not rendered (never happens in the scenes)
    uv, _ = cv2.projectPoints(pts, plane.rvec, plane.tvec, cam.k_array(), cam.dist_array())
    uv = uv.reshape(-1, 2)
    x0, y0 = np.floor(uv.min(0)).astype(int) - pad
    x1, y1 = np.ceil(uv.max(0)).astype(int) + pad
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, cam.width), min(y1, cam.height)
    if x1 <= x0 or y1 <= y0:
        return None
    return int(x0), int(y0), int(x1), int(y1)


_RAYS: dict = {}


def _undistort_grid(cam: CameraModel, ss: int, x0: int, y0: int, x1: int, y1: int):
    """Normalised undistorted coordinates (x, y) of the sub-pixel sample centres of a pixel box."""
    w, h = x1 - x0, y1 - y0
    off = (np.arange(ss) + 0.5) / ss - 0.5
    us = (x0 + np.repeat(np.arange(w), ss) + np.tile(off, w)).astype(np.float64)
    vs = (y0 + np.repeat(np.arange(h), ss) + np.tile(off, h)).astype(np.float64)
    U, V = np.meshgrid(us, vs)
    pix = np.stack([U.ravel(), V.ravel()], 1).reshape(-1, 1, 2)
    # the inverse of the distortion model (iterative, converged well below a thousandth of a pixel)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-10)
    xn = cv2.undistortPoints(pix, cam.k_array(), cam.dist_array(), None, None, None, crit).reshape(V.shape + (2,))
    return xn[..., 0].astype(np.float32), xn[..., 1].astype(np.float32)


def _rays(cam: CameraModel, ss: int, x0: int, y0: int, x1: int, y1: int):
    """_undistort_grid of the box, from a whole-frame cache when the frame is small enough (the
    simulation renders thousands of frames with one camera)."""
    if cam.width * cam.height * ss * ss > 4_200_000:
        return _undistort_grid(cam, ss, x0, y0, x1, y1)
    key = (tuple(map(tuple, cam.K)), tuple(cam.dist), cam.width, cam.height, ss)
    grid = _RAYS.get(key)
    if grid is None:
        if len(_RAYS) > 4:
            _RAYS.clear()
        grid = _RAYS[key] = _undistort_grid(cam, ss, 0, 0, cam.width, cam.height)
    return grid[0][y0 * ss:y1 * ss, x0 * ss:x1 * ss], grid[1][y0 * ss:y1 * ss, x0 * ss:x1 * ss]


def _draw_plane(img: np.ndarray, plane: Plane, cam: CameraModel, ss: int) -> None:
    box = _outline(plane, cam, pad=3)
    if box is None:
        return
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    xn, yn = _rays(cam, ss, x0, y0, x1, y1)
    R, _ = cv2.Rodrigues(plane.rvec)
    H = np.column_stack([R[:, 0], R[:, 1], plane.tvec])  # plane (X, Y, 1) -> normalised image point
    Hi = np.linalg.inv(H)
    den = Hi[2, 0] * xn + Hi[2, 1] * yn + Hi[2, 2]
    X = (Hi[0, 0] * xn + Hi[0, 1] * yn + Hi[0, 2]) / den
    Y = (Hi[1, 0] * xn + Hi[1, 1] * yn + Hi[1, 2]) / den
    th, tw = plane.texture.shape[:2]
    mx = ((X / plane.width + 0.5) * tw - 0.5).astype(np.float32)
    my = ((0.5 - Y / plane.height) * th - 0.5).astype(np.float32)
    tex = plane.texture.astype(np.float32)
    # prefilter the texture when it is much finer than the samples (no aliasing of the cells)
    scale = min(tw / max(w * ss, 1), th / max(h * ss, 1))
    if scale > 2.0:
        k = int(scale) | 1
        tex = cv2.GaussianBlur(tex, (k, k), 0.4 * scale)
    sampled = cv2.remap(tex, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=-1.0)
    inside = sampled >= 0.0
    region = img[y0:y1, x0:x1]
    cur = np.repeat(np.repeat(region, ss, 0), ss, 1)
    merged = np.where(inside, sampled, cur)
    if ss > 1:
        merged = merged.reshape(h, ss, w, ss).mean(axis=(1, 3))
    img[y0:y1, x0:x1] = merged


def render(cam: CameraModel, planes: list[Plane], background: float = 110.0, ss: int = 3,
           noise_sigma: float = 0.0, rng: np.random.Generator | None = None,
           contrast: tuple[float, float] = (25.0, 230.0)) -> np.ndarray:
    """One 8-bit gray frame of ``planes`` (drawn in order, later ones on top). Texture 0 / 255
    map to ``contrast`` (printed black / white under the scene's light)."""
    img = np.full((cam.height, cam.width), float(background), np.float32)
    lo, hi = contrast
    for pl in planes:
        scaled = Plane(pl.texture.astype(np.float32) * ((hi - lo) / 255.0) + lo, pl.width, pl.height, pl.rvec, pl.tvec)
        _draw_plane(img, scaled, cam, ss)
    if noise_sigma > 0:
        rng = rng or np.random.default_rng(0)
        img += rng.standard_normal(img.shape, dtype=np.float32) * np.float32(noise_sigma)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def render_blurred(cam: CameraModel, planes_at: list[list[Plane]], **kw) -> np.ndarray:
    """Exposure blur: the mean of the frames rendered at poses along the exposure (one list of
    planes per instant), then the noise once."""
    noise = kw.pop("noise_sigma", 0.0)
    rng = kw.pop("rng", None)
    acc = np.zeros((cam.height, cam.width), np.float32)
    for planes in planes_at:
        acc += render(cam, planes, **kw)
    img = acc / np.float32(max(len(planes_at), 1))
    if noise > 0:
        img += (rng or np.random.default_rng(0)).standard_normal(img.shape, dtype=np.float32) * np.float32(noise)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def look_at(eye, target, up=(0.0, -1.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """(rvec, tvec) of the transform world -> camera for a camera at ``eye`` looking at ``target``
    (``up`` the world direction that shows as up in the image, i.e. -y of the camera)."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, [1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])  # rows: camera axes in the world
    rvec, _ = cv2.Rodrigues(R)
    return rvec.ravel(), -R @ eye


def compose(rvec_a, tvec_a, rvec_b, tvec_b) -> tuple[np.ndarray, np.ndarray]:
    """T_a T_b for (rvec, tvec) transforms (X -> R X + t)."""
    Ra, _ = cv2.Rodrigues(np.asarray(rvec_a, float))
    Rb, _ = cv2.Rodrigues(np.asarray(rvec_b, float))
    r, _ = cv2.Rodrigues(Ra @ Rb)
    return r.ravel(), Ra @ np.asarray(tvec_b, float) + np.asarray(tvec_a, float)
