"""The ESC input model (firmware/hostlib/chips/sim_fast_esc.cpp), driven from Python: the
four ESCs decode the firmware's PWM pins the way a hobby ESC does, in one call per
lockstep step.

- throttle [%] = (pulse - min) / (max - min) * 100, clamped to [0, 100] (pulse = 1000 +
  10 u us for standard PWM; OneShot125 is the same at one eighth of the width);
- arming: silent until a low-throttle pulse (below ``arm_below_pct``) has been seen
  continuously for ``arm_time_s``: a high pulse at power-up never spins the motor;
- pulses outside ``accept_us`` are noise (counted in ``rejected``); ``signal_timeout_s``
  without a valid pulse disarms the ESC.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ...fw import boards, fwlib

__all__ = ["CDEF", "EscConfig", "FastEscs", "FastEscView"]


@dataclass(frozen=True)
class EscConfig:
    """One ESC's input decoder settings (a BLHeli-style hobby ESC's defaults)."""
    pulse_min_us: float = 1000.0
    pulse_max_us: float = 2000.0
    oneshot125: bool = False
    arm_time_s: float = 0.5
    arm_below_pct: float = 2.0
    signal_timeout_s: float = 0.1
    accept_us: tuple[float, float] = (800.0, 2200.0)  # in PWM units; divided by 8 for OneShot125

# the C surface, read from the header the library is compiled with
CDEF = fwlib.header_cdef("sim_fast_esc.h")


class FastEscView:
    """One C++ ESC: pulse, throttle() (0 unless armed), armed, rejected."""

    def __init__(self, lib, ch: int) -> None:
        self._lib, self.ch = lib, ch

    def pulse(self, width_us: float, t_s: float) -> None:
        self._lib.ah_fast_esc_pulse(self.ch, float(width_us), float(t_s))

    def throttle(self) -> float:
        return float(self._lib.ah_fast_esc_throttle(self.ch))

    @property
    def armed(self) -> bool:
        return bool(self._lib.ah_fast_esc_armed(self.ch))

    @property
    def rejected(self) -> int:
        return int(self._lib.ah_fast_esc_rejected(self.ch))


class FastEscs:
    """The four C++ ESC decoders, with the given settings (default: EscConfig())."""

    def __init__(self, configs: list[EscConfig] | None = None, path: str | Path | None = None) -> None:
        self.ffi, self.lib = fwlib.load(CDEF, path)
        self._board = boards.hold(path)  # the decoders live on the board selected now: keep it
        configs = configs or [EscConfig() for _ in range(4)]
        if len(configs) != 4:
            raise ValueError("four ESC configurations expected")
        for ch, e in enumerate(configs):
            lo, hi = e.accept_us
            args = (e.pulse_min_us, e.pulse_max_us, e.arm_time_s, e.arm_below_pct, e.signal_timeout_s, lo, hi)
            if not all(math.isfinite(float(v)) for v in args) or self.lib.ah_fast_esc_config(
                    ch, float(e.pulse_min_us), float(e.pulse_max_us), int(bool(e.oneshot125)), float(e.arm_time_s),
                    float(e.arm_below_pct), float(e.signal_timeout_s), float(lo), float(hi)) != 0:
                raise ValueError(f"ESC {ch}: configuration the decoder refuses: {e!r}")
        self.escs = [FastEscView(self.lib, ch) for ch in range(4)]
        self._out = self.ffi.new("double[4]")
        self._step = self.lib.ah_fast_esc_step

    def step(self, t_s: float) -> list[float]:
        """Each ESC decodes the pulse on its PWM pin at t_s; the four throttles [%]."""
        self._step(t_s, self._out)
        return self.ffi.unpack(self._out, 4)
