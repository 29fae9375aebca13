"""Perturbations of a running SITL that no one tuned the stack to, as scenario hooks for
tests, benchmarks and the ``aerohook sim`` perturbation flags:

- ``camera_latency(sitl, seconds, stamped=True, timesync=True)``: every
  VISION_POSITION_ESTIMATE reaches the firmware ``seconds`` after the exposure it
  describes. Stamped frames carry the exposure time on the vehicle's clock (what the
  vision companion does after TIMESYNC); unstamped ones carry 0. With ``timesync`` the
  companion first sends a TIMESYNC request, as ``aerohook.vision`` does: the link has
  promised stamps.
- ``gyro_bias_step(rad_s, at_s, axis)``: at ``at_s`` the IMU chips' gyro bias jumps by
  ``rad_s`` along ``axis`` (unit vector; default (1, 1, 1)/sqrt(3), so the step's norm is
  ``rad_s``), what a change of IMU or a thermal shock does.
- ``imu_primary_stuck(sitl)`` / ``imu_primary_lost(sitl)``: only the LSM6DSOX freezes
  its output registers / vanishes from the bus; the MPU6050 stays live.

Each returns nothing and lasts to the end of the run; ``gyro_bias_step`` returns an
``each_step(sitl)`` callback for ``sitl_flight.fly`` (or call ``.apply(sitl, t)``).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from .sitl import LINK_COMPANION

__all__ = ["camera_latency", "GyroBiasStep", "gyro_bias_step", "imu_primary_stuck", "imu_primary_lost"]


def camera_latency(sitl, seconds: float, *, stamped: bool = True, timesync: bool = True, from_s: float = 0.0) -> None:
    """Hold every camera frame exposed from ``from_s`` on ``seconds`` before it reaches the
    firmware (see the module); earlier frames arrive at once."""
    if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds >= 0.0):
        raise ValueError(f"camera latency must be finite and >= 0 s, got {seconds!r}")
    delay_us = int(round(seconds * 1e6))
    from_us = int(round(from_s * 1e6))
    queue: deque[tuple[int, bytes]] = deque()
    take_camera = sitl._camera
    real_send = sitl.send
    if not stamped:
        encode = sitl.pi.vision_position_estimate_encode
        sitl.pi.vision_position_estimate_encode = (
            lambda usec, *rest: encode(0 if sitl.t_us >= from_us else usec, *rest))
    if timesync:
        # a TIMESYNC request (tc1 = 0) from the companion: after it the firmware expects stamps
        real_send(LINK_COMPANION, sitl.pi.timesync_encode(0, 1).pack(sitl.pi))

    def held_camera(tr) -> None:
        frames: list[bytes] = []

        def capture(link: int, msg) -> None:
            if link == LINK_COMPANION:
                frames.append(bytes(msg))
            else:
                real_send(link, msg)

        sitl.send = capture
        try:
            take_camera(tr)
        finally:
            sitl.send = real_send
        for f in frames:
            queue.append((sitl.t_us + (delay_us if sitl.t_us >= from_us else 0), f))
        while queue and queue[0][0] <= sitl.t_us:
            real_send(LINK_COMPANION, queue.popleft()[1])

    sitl._camera = held_camera


@dataclass
class GyroBiasStep:
    rad_s: float
    at_s: float
    axis: tuple[float, float, float] = (1.0, 1.0, 1.0)
    done: bool = False

    def apply(self, sitl, t: float) -> None:
        if self.done or t < self.at_s:
            return
        n = math.sqrt(sum(a * a for a in self.axis))
        b = sitl.cfg.gyro_bias
        sitl.cfg.gyro_bias = tuple(b[k] + self.rad_s * self.axis[k] / n for k in range(3))
        self.done = True

    def __call__(self, sitl) -> None:  # sitl_flight.fly's each_step
        self.apply(sitl, sitl.t_us * 1e-6)


def gyro_bias_step(rad_s: float, at_s: float, axis: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> GyroBiasStep:
    for name, v in (("rad_s", rad_s), ("at_s", at_s)):
        if not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise ValueError(f"gyro bias step: {name} must be finite, got {v!r}")
    if at_s < 0.0 or not any(axis):
        raise ValueError("gyro bias step: at_s >= 0 and a non-zero axis")
    return GyroBiasStep(float(rad_s), float(at_s), tuple(float(a) for a in axis))


def imu_primary_stuck(sitl) -> None:
    """The LSM6DSOX keeps its last sample; the MPU6050 follows the truth (with its noise)
    (the ``imu_stuck:primary`` fault)."""
    from .sitl_faults import apply_fault
    apply_fault(sitl, "imu_stuck", "primary")


def imu_primary_lost(sitl) -> None:
    """The LSM6DSOX vanishes from the bus (no ACK); the MPU6050 answers."""
    from ..fw.sensors import Fault
    sitl.inject_i2c_fault("lsm", Fault.VANISH)
