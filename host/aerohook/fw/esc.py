"""The firmware's ESC outputs (firmware/src/esc/) on the host PWM model, through
build/host/libah_fw.so (`make fwlib`): throttle in, the pulses on the four pins out."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from . import fwlib

# the C surface, read from the header the library is compiled with
_CDEF = fwlib.header_cdef("esc_api.h")

_lib_cache: tuple | None = None
FORCED = ("none", "disarmed", "watchdog_reset", "command_timeout", "not_configured")
RESET_CAUSES = {"power_on": 0, "watchdog": 1, "software": 2, "unknown": 3}
DEFAULT_PINS = (4, 5, 6, 9)  # FlexPWM2 SM0, SM1, SM2 A/B: one timer module (HARDWARE.md 6.2)


def _lib():
    global _lib_cache
    if _lib_cache is None:
        _lib_cache = fwlib.load(_CDEF)
    return _lib_cache


def vehicle_pulse_range() -> tuple[float, float]:
    """ESC pulse end points [us] compiled into the firmware from params.toml."""
    ffi, lib = _lib()
    out = ffi.new("float[2]")
    lib.ahesc_vehicle_pulse_range(out)
    return float(out[0]), float(out[1])


class EscOutputs:
    def __init__(self, *, oneshot125: bool = False, pins: Sequence[int] = DEFAULT_PINS,
                 pulse_min_us: float = 1000.0, pulse_max_us: float = 2000.0, command_timeout_us: int = 100_000,
                 reset_cause: str = "power_on", now: int = 0) -> None:
        ffi, lib = _lib()
        if len(pins) != 4:
            raise ValueError("four ESC pins")
        self._mem = ffi.new("uint8_t[]", int(lib.ahesc_size()))
        self.configured = bool(lib.ahesc_init(self._mem, 1 if oneshot125 else 0, ffi.new("uint8_t[4]", list(pins)),
                                              pulse_min_us, pulse_max_us, command_timeout_us,
                                              RESET_CAUSES[reset_cause], now))

    def arm(self, armed: bool, now: int) -> bool:
        return bool(_lib()[1].ahesc_arm(self._mem, int(armed), now))

    def clear_reset_lockout(self) -> None:
        _lib()[1].ahesc_clear_reset_lockout(self._mem)

    def set_throttle(self, u_percent: Sequence[float], now: int) -> None:
        ffi, lib = _lib()
        u = np.asarray(u_percent, dtype=np.float64)
        if u.shape != (4,):
            raise ValueError("throttle must have 4 entries")
        lib.ahesc_set_throttle(self._mem, ffi.new("float[4]", [float(x) for x in u]), now)

    def update(self, now: int) -> None:
        _lib()[1].ahesc_update(self._mem, now)

    def pulses_us(self) -> np.ndarray:
        """High time on each pin [us], as the timer makes it (quantised)."""
        lib = _lib()[1]
        return np.array([lib.ahesc_pin_pulse_us(self._mem, k) for k in range(4)], dtype=np.float64)

    def commanded_pulses_us(self) -> np.ndarray:
        lib = _lib()[1]
        return np.array([lib.ahesc_commanded_pulse_us(self._mem, k) for k in range(4)], dtype=np.float64)

    def frequencies_hz(self) -> np.ndarray:
        lib = _lib()[1]
        return np.array([lib.ahesc_pin_frequency_hz(self._mem, k) for k in range(4)], dtype=np.float64)

    def pins(self) -> list[int]:
        lib = _lib()[1]
        return [int(lib.ahesc_pin(self._mem, k)) for k in range(4)]

    def duties(self) -> list[int]:
        lib = _lib()[1]
        return [int(lib.ahesc_pin_duty(self._mem, k)) for k in range(4)]

    @property
    def forced_min(self) -> str:
        return FORCED[_lib()[1].ahesc_forced_min(self._mem)]

    @property
    def armed(self) -> bool:
        return bool(_lib()[1].ahesc_armed(self._mem))

    @property
    def rejected(self) -> int:
        return int(_lib()[1].ahesc_rejected(self._mem))

    def start_calibration(self, now: int, high_us: int, low_us: int) -> bool:
        """End-point calibration: maximum pulse for high_us, then minimum for low_us."""
        return bool(_lib()[1].ahesc_start_calibration(self._mem, now, high_us, low_us))

    @property
    def calibration_phase(self) -> str:
        return ("idle", "high", "low")[_lib()[1].ahesc_calibration_phase(self._mem)]
