"""Control allocation of the C core (shared_c/src/flight/ah_alloc.c): body thrust and
torques -> rotor thrusts -> throttles, with roll/pitch protected under saturation."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .core.ffi import check, dptr, f64, ffi, lib
from .params import Params, default

__all__ = ["Allocator", "Allocation"]


@dataclass(frozen=True)
class Allocation:
    thrusts: np.ndarray    # (4,) rotor thrusts [N]
    throttles: np.ndarray  # (4,) [%]
    achieved: np.ndarray   # (4,) [T, tx, ty, tz] the rotors actually produce
    yaw_reduced: bool
    thrust_shifted: bool
    roll_pitch_reduced: bool


class Allocator:
    """Allocation for one vehicle; the 4x4 mixing matrix is built once."""

    def __init__(self, params: Params | None = None):
        self.params = params or default()
        self._vehicle = self.params.to_c()
        self._al = ffi.new("ah_alloc_t *")
        check(lib.ah_alloc_init(self._al, self._vehicle), "ah_alloc_init")

    @property
    def matrix(self) -> np.ndarray:
        """A with [T, tx, ty, tz] = A f."""
        return np.frombuffer(ffi.buffer(self._al.a), dtype=np.float64).reshape(4, 4).copy()

    @property
    def f_max(self) -> float:
        return float(self._al.f_max)

    def solve(self, thrust: float, torque_B, battery_v: float = 0.0) -> Allocation:
        w = f64([thrust, *np.asarray(torque_B, dtype=float).ravel()], (4,), "wrench")
        out = ffi.new("ah_alloc_result_t *")
        check(lib.ah_alloc_solve(self._al, dptr(w), float(battery_v), out), "ah_alloc_solve")
        fl = out.flags
        return Allocation(np.array(list(out.f)), np.array(list(out.u)), np.array(list(out.achieved)),
                          bool(fl & lib.AH_ALLOC_YAW_REDUCED), bool(fl & lib.AH_ALLOC_THRUST_SHIFTED),
                          bool(fl & lib.AH_ALLOC_RP_REDUCED))

    def throttle(self, thrust: float, battery_v: float = 0.0) -> float:
        return float(lib.ah_alloc_throttle(self._al, float(thrust), float(battery_v)))
