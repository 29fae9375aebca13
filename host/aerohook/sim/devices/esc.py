"""ESC input simulator: decodes the pulse train the flight controller sends to one
ESC (standard 50-490 Hz PWM, 1000-2000 us, or OneShot125 at 125-250 us) the way a
hobby ESC does.

- throttle [%] = (pulse - min) / (max - min) * 100, clamped to [0, 100] (SPEC: pulse
  = 1000 + 10 u us);
- arming: the ESC stays silent until it has seen a low-throttle pulse (below
  ``arm_below_pct``) continuously for ``arm_time_s``; a high pulse at power-up never
  spins the motor;
- pulses outside ``accept_us`` (per protocol) are rejected as noise: they count as
  no signal, and after ``signal_timeout_s`` without a valid pulse the ESC disarms and
  must be armed again.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["EscSim"]

_ONESHOT_DIVIDER = 8.0


@dataclass
class EscSim:
    pulse_min_us: float = 1000.0
    pulse_max_us: float = 2000.0
    oneshot125: bool = False
    arm_time_s: float = 0.5
    arm_below_pct: float = 2.0
    signal_timeout_s: float = 0.1
    accept_us: tuple[float, float] = (800.0, 2200.0)  # in PWM units; divided by 8 for OneShot125

    def __post_init__(self) -> None:
        if not self.pulse_max_us > self.pulse_min_us > 0:
            raise ValueError("ESC pulse range must be increasing and positive")
        self.armed = False
        self.rejected = 0
        self._throttle = 0.0
        self._low_since: float | None = None
        self._last_valid: float | None = None

    def _scale(self) -> float:
        return _ONESHOT_DIVIDER if self.oneshot125 else 1.0

    def pulse(self, width_us: float, t_s: float) -> None:
        """One frame of the input signal: high time [us] seen at time t_s [s]."""
        scale = _ONESHOT_DIVIDER if self.oneshot125 else 1.0
        lo, hi = self.accept_us
        if not (math.isfinite(width_us) and lo / scale <= width_us <= hi / scale):
            self.rejected += 1
            self.check_signal(t_s)
            return
        w = width_us * scale
        u = (w - self.pulse_min_us) / (self.pulse_max_us - self.pulse_min_us) * 100.0
        u = 100.0 if u > 100.0 else 0.0 if u < 0.0 else u
        self._last_valid = t_s
        if not self.armed:
            if u < self.arm_below_pct:
                if self._low_since is None:
                    self._low_since = t_s
                if t_s - self._low_since >= self.arm_time_s:
                    self.armed = True
            else:
                self._low_since = None
        self._throttle = u

    def check_signal(self, t_s: float) -> None:
        """Signal loss: no valid pulse for signal_timeout_s -> disarm."""
        if self._last_valid is None or t_s - self._last_valid > self.signal_timeout_s:
            self.armed = False
            self._low_since = None
            self._throttle = 0.0

    def throttle(self) -> float:
        """Throttle [%] the ESC drives the motor with (0 when not armed)."""
        return self._throttle if self.armed else 0.0
