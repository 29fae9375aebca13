"""The fence zones' geometry (firmware/src/mavlink/fence_zones.h, through the host
library's fence_api.h) against hand-computed cases in the local NED plane: points in
and out of convex and concave polygons of either winding, circles, and the breach rule
(outside every inclusion zone, or inside any exclusion zone; NaN is a breach)."""
from __future__ import annotations

import math

import pytest


@pytest.fixture(scope="module")
def lib(make_target):
    make_target("fwlib")
    from aerohook.fw import fwlib

    ffi, lib = fwlib.load(fwlib.header_cdef("fence_api.h"))
    return ffi, lib


def _poly(lib, pts, north, east):
    ffi, c = lib
    v = ffi.new("double[]", [x for p in pts for x in p])
    return c.ahfence_in_polygon(v, len(pts), north, east)


SQUARE = [(0, 0), (0, 2), (2, 2), (2, 0)]                      # 2 m square, (north, east)
L_SHAPE = [(0, 0), (0, 3), (1, 3), (1, 1), (3, 1), (3, 0)]     # concave: the notch is north > 1 and east > 1


@pytest.mark.parametrize("pts", [SQUARE, SQUARE[::-1]], ids=["clockwise", "counter-clockwise"])
def test_square_either_winding(lib, pts):
    assert _poly(lib, pts, 1.0, 1.0) == 1
    assert _poly(lib, pts, 1.9, 0.1) == 1
    assert _poly(lib, pts, 3.0, 1.0) == 0       # north of it
    assert _poly(lib, pts, 1.0, -0.1) == 0      # just west
    assert _poly(lib, pts, -1.0, -1.0) == 0


def test_concave_polygon_notch_is_outside(lib):
    assert _poly(lib, L_SHAPE, 0.5, 2.5) == 1   # the east arm
    assert _poly(lib, L_SHAPE, 2.5, 0.5) == 1   # the north arm
    assert _poly(lib, L_SHAPE, 2.0, 2.0) == 0   # the notch: in the bounding box, outside the shape
    assert _poly(lib, L_SHAPE, 1.5, 1.5) == 0


def test_triangle_against_its_edge_line(lib):
    tri = [(0, 0), (4, 0), (0, 4)]               # inside: north + east < 4, both > 0
    assert _poly(lib, tri, 1.9, 1.9) == 1
    assert _poly(lib, tri, 2.1, 2.1) == 0
    assert _poly(lib, tri, 3.9, 0.05) == 1
    assert _poly(lib, tri, 0.05, 4.1) == 0


def test_circle(lib):
    _, c = lib
    # centre (1, 2), radius 1.5: (2.2, 2.8) is sqrt(1.44 + 0.64) = 1.442 m away, (2, 3.2) sqrt(1 + 1.44) = 1.562 m
    assert c.ahfence_in_circle(1.0, 2.0, 1.5, 2.2, 2.8) == 1
    assert c.ahfence_in_circle(1.0, 2.0, 1.5, 2.0, 3.2) == 0


def _breached(lib, zones, north, east):
    """zones: (kind 0 polygon / 1 circle, inclusion, points, radius)."""
    ffi, c = lib
    kind = ffi.new("int[]", [z[0] for z in zones] or [0])
    inc = ffi.new("int[]", [z[1] for z in zones] or [0])
    n = ffi.new("int[]", [len(z[2]) for z in zones] or [0])
    r = ffi.new("double[]", [z[3] for z in zones] or [0.0])
    v = ffi.new("double[]", [x for z in zones for p in z[2] for x in p] or [0.0])
    return c.ahfence_breached(kind, inc, n, r, len(zones), v, north, east)


def test_breach_rule(lib):
    keep_in = (0, 1, SQUARE, 0.0)
    hole = (1, 0, [(1.0, 1.0)], 0.5)              # exclusion circle in the square's middle
    other = (1, 1, [(10.0, 10.0)], 1.0)           # a second inclusion zone far away
    assert _breached(lib, [], 100.0, 100.0) == 0  # no zones: only the cylinder judges
    assert _breached(lib, [keep_in], 0.2, 0.2) == 0
    assert _breached(lib, [keep_in], 2.5, 0.2) == 1
    assert _breached(lib, [keep_in, hole], 1.2, 1.2) == 1       # 0.28 m from the hole's centre
    assert _breached(lib, [keep_in, hole], 1.6, 1.0) == 0       # 0.6 m: outside the hole, inside the square
    assert _breached(lib, [keep_in, other], 10.5, 10.0) == 0    # inside one of the inclusion zones is enough
    assert _breached(lib, [keep_in, other], 5.0, 5.0) == 1
    assert _breached(lib, [hole], 5.0, 5.0) == 0                # exclusions only: everywhere else is allowed
    assert _breached(lib, [keep_in], math.nan, 1.0) == 1
