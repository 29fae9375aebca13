"""The mission spans' 100 Hz figures (largest tilt, touchdown speed, carried height) taken
over a span's samples at once are the step-by-step loop's running maxima, to the last
bit: random attitudes, ties, signed zeros, tilts past 90 deg, and NaN (where the loop
itself runs)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aerohook.sim.sitl_lockstep import SAMPLE_DTYPE
from aerohook.sim.sitl_mission import _tilt
from aerohook.sim.sitl_mission_spans import _hundred_hz_figures


def _loop(out: dict, s: np.ndarray) -> None:
    """The loop's rules, one sample at a time (the reference)."""
    for row in s:
        out["max_tilt"] = max(out["max_tilt"], _tilt(row["xi"][3:7]))
        if row["contact"]:
            out["max_touch"] = max(out["max_touch"], -float(row["nu"][2]))
        if row["pallet_carried"]:
            out["carried_z"] = max(out["carried_z"], float(row["pallet_z"]))


def _samples(g: np.random.Generator, n: int) -> np.ndarray:
    s = np.zeros(n, SAMPLE_DTYPE)
    s["xi"][:, 3:7] = g.normal(size=(n, 4)) * g.choice([1e-3, 1.0, 1e3], size=(n, 1))
    s["contact"] = g.integers(0, 2, n)
    s["pallet_carried"] = g.integers(0, 2, n)
    s["nu"][:, 2] = np.round(g.normal(size=n), 1)  # ties
    s["pallet_z"] = g.choice([0.0, -0.0, 0.25, 0.5], size=n)  # signed zeros and ties
    return s


def _start() -> dict:
    return {"max_tilt": 0.0, "max_touch": 0.0, "carried_z": -math.inf}


@pytest.mark.parametrize("seed", range(6))
def test_the_span_figures_are_the_loops_bit_for_bit(seed):
    g = np.random.default_rng(seed)
    a, b = _start(), _start()
    for _ in range(30):
        s = _samples(g, int(g.integers(0, 40)))
        _hundred_hz_figures(a, s, _tilt)
        _loop(b, s)
    for k in a:
        assert a[k] == b[k] and math.copysign(1.0, a[k]) == math.copysign(1.0, b[k]), (k, a, b)
    assert a["max_tilt"] > math.pi / 2  # upside-down attitudes were among them


def test_a_nan_sample_takes_the_loops_own_way():
    g = np.random.default_rng(9)
    s = _samples(g, 20)
    s["nu"][3, 2] = math.nan
    s["contact"][3] = 1
    a, b = _start(), _start()
    _hundred_hz_figures(a, s, _tilt)
    _loop(b, s)
    assert a == b
