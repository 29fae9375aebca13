"""Output-data-rate clock shared by the simulators: a sample is due every 1/odr s."""
from __future__ import annotations

import math


class OdrClock:
    def __init__(self) -> None:
        self.next_us: float | None = None

    def due(self, now_us: int, odr_hz: float) -> bool:
        """True once per elapsed sample period (missed periods are dropped, like a chip
        that overwrites its output registers)."""
        if odr_hz <= 0.0:
            self.next_us = None
            return False
        period = 1e6 / odr_hz
        if self.next_us is None:
            self.next_us = now_us + period
            return False
        if now_us < self.next_us:
            return False
        self.next_us += period * (math.floor((now_us - self.next_us) / period) + 1)
        return True
