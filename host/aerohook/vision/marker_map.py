"""Marker map (TOML): where each marker is, how big, and which ones are on the pallet.

    dictionary = "DICT_4X4_50"      # optional, the default
    size = 0.10                     # optional default side [m] (black border to black border)

    [[marker]]
    id = 0
    position = [0.0, 0.0, 0.0]      # marker centre in {W} (ENU) [m]
    q = [1.0, 0.0, 0.0, 0.0]        # marker frame -> {W}, [w, x, y, z]; identity: lying face up,
                                    # its x east, y north (OpenCV's marker frame: z out of the face)
    size = 0.15                     # optional, else the file's size

    [[marker]]
    id = 7
    pallet = true                   # on the pallet: position / q are in the pallet's frame
    position = [0.0, 0.0, 0.12]

Ground markers (pallet = false) localise the vehicle; pallet markers give the pallet's pose
(LANDING_TARGET). A duplicate id, an id outside the dictionary or a malformed entry is a
VisionError naming the marker.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

from .dictionaries import DEFAULT_DICT, VisionError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib  # type: ignore[no-redef]


@dataclass
class MapMarker:
    id: int
    size: float
    position: tuple[float, float, float]
    q: tuple[float, float, float, float]     # [w, x, y, z], marker -> world (or -> pallet)
    pallet: bool = False


@dataclass
class MarkerMap:
    dictionary: str
    markers: dict[int, MapMarker]

    def ground(self) -> list[MapMarker]:
        return [m for m in self.markers.values() if not m.pallet]

    def pallet(self) -> list[MapMarker]:
        return [m for m in self.markers.values() if m.pallet]

    def sizes(self) -> dict[int, float]:
        return {i: m.size for i, m in self.markers.items()}


def _vec(entry: dict, key: str, n: int, default, where: str) -> tuple[float, ...]:
    v = entry.get(key, default)
    try:
        out = tuple(float(x) for x in v)
    except (TypeError, ValueError):
        raise VisionError(f"{where}: {key} must be {n} numbers") from None
    if len(out) != n or not all(math.isfinite(x) for x in out):
        raise VisionError(f"{where}: {key} must be {n} finite numbers, got {v!r}")
    return out


def parse(raw: dict, source: str = "marker map") -> MarkerMap:
    from . import dictionaries

    name = raw.get("dictionary", DEFAULT_DICT)
    d = dictionaries.get(name)
    n_ids = d.bytesList.shape[0]
    default_size = raw.get("size", 0.10)
    entries = raw.get("marker", [])
    if not isinstance(entries, list) or not entries:
        raise VisionError(f"{source}: no [[marker]] entries")
    markers: dict[int, MapMarker] = {}
    for k, e in enumerate(entries):
        where = f"{source}: marker #{k + 1}"
        if not isinstance(e, dict) or "id" not in e:
            raise VisionError(f"{where}: needs an id")
        mid = e["id"]
        if not isinstance(mid, int) or isinstance(mid, bool) or not 0 <= mid < n_ids:
            raise VisionError(f"{where}: id {mid!r} is not in {name} (0..{n_ids - 1})")
        where = f"{source}: marker {mid}"
        if mid in markers:
            raise VisionError(f"{source}: duplicate marker id {mid}")
        size = e.get("size", default_size)
        if not isinstance(size, (int, float)) or not (math.isfinite(size) and size > 0):
            raise VisionError(f"{where}: size must be > 0 m, got {size!r}")
        pos = _vec(e, "position", 3, None if "position" not in e else e["position"], where) \
            if "position" in e else None
        if pos is None:
            raise VisionError(f"{where}: needs a position [x, y, z]")
        q = _vec(e, "q", 4, (1.0, 0.0, 0.0, 0.0), where)
        nq = math.sqrt(sum(v * v for v in q))
        if abs(nq - 1.0) > 1e-3:
            raise VisionError(f"{where}: q must be a unit quaternion [w, x, y, z], |q| = {nq:.4f}")
        pallet = e.get("pallet", False)
        if not isinstance(pallet, bool):
            raise VisionError(f"{where}: pallet must be true or false")
        markers[mid] = MapMarker(mid, float(size), pos, tuple(v / nq for v in q), pallet)  # type: ignore[arg-type]
    return MarkerMap(name, markers)


def load(path: str | Path) -> MarkerMap:
    p = Path(path)
    if not p.is_file():
        raise VisionError(f"{path}: no such marker map")
    try:
        raw = tomllib.loads(p.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise VisionError(f"{path}: not TOML ({e})") from None
    return parse(raw, str(path))


_TRANSFORMS: dict = {}


def transform(m: MapMarker):
    """(R, t) of the marker frame -> its parent frame ({W}, or the pallet's) as numpy arrays
    (cached: every frame asks; the arrays are shared, do not modify them)."""
    key = (m.position, m.q)
    rt = _TRANSFORMS.get(key)
    if rt is None:
        import numpy as np

        from .. import rotation

        R = rotation.to_matrix(np.array(m.q, float))  # the project's R(q) (eq 3.12, sign corrected)
        rt = _TRANSFORMS[key] = (R, np.array(m.position, float))
    return rt


_CORNERS: dict = {}


def corners_in_parent(m: MapMarker):
    """The marker's four corners (OpenCV order) in its parent frame, 4 x 3 (cached: called per frame)."""
    key = (m.id, m.size, m.position, m.q)
    c = _CORNERS.get(key)
    if c is None:
        from .detect import square_points

        R, t = transform(m)
        c = _CORNERS[key] = square_points(m.size) @ R.T + t
    return c
