"""Faults injected into a running SITL, for anyone to try (`aerohook sim --hover
--fault KIND@T`, repeatable) and for the failsafe tests.

Kinds (what the hardware would do):

- ``imu_lost``: both IMUs stop answering (LSM6DSOX and MPU6050 vanish from the bus);
- ``imu_stuck``: both IMUs keep answering with one frozen sample (the chips' output
  registers stop updating, as a latched-up sensor does);
- ``imu_lost:primary`` / ``imu_stuck:primary`` (``:fallback``): only that IMU (the
  LSM6DSOX / the MPU6050); the other lives on, and the vehicle keeps flying on it;
- ``i2c_stuck``: the Wire bus's SDA line held low by a slave: every sensor on it is gone;
- ``camera_lost``: the Raspberry Pi's VISION_POSITION_ESTIMATE frames stop;
- ``servo_lost``: the XH430s stop replying on the RS485 bus (the servos keep their last goal);
- ``gcs_lost``: the ground station's HEARTBEATs stop.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..cli_errors import UserError, did_you_mean
from ..fw.sensors import Fault

__all__ = ["FAULT_KINDS", "FaultSpec", "parse_fault", "apply_fault"]

FAULT_KINDS = ("imu_lost", "imu_stuck", "i2c_stuck", "camera_lost", "servo_lost", "gcs_lost")
# kinds that may name one IMU (KIND:IMU@T); without it they hit both
IMU_TARGETS = {"primary": "lsm", "fallback": "mpu"}
_PER_IMU = ("imu_lost", "imu_stuck")
_FROZEN_BIT = {"lsm": 1, "mpu": 2}  # Sitl.imu_frozen


@dataclass(frozen=True, order=True)
class FaultSpec:
    t_s: float
    kind: str
    imu: str = ""  # "primary" / "fallback": that IMU only (imu_lost, imu_stuck); "" both


def parse_fault(spec: str) -> FaultSpec:
    """'imu_lost@2.5' -> FaultSpec(2.5, 'imu_lost'), 'imu_stuck:primary@3' ->
    FaultSpec(3.0, 'imu_stuck', 'primary'); UserError saying why otherwise."""
    head, sep, when = spec.partition("@")
    if not sep:
        raise UserError(f"--fault expects KIND@T (seconds), got {spec!r}")
    kind, colon, imu = head.partition(":")
    if colon and kind in _PER_IMU and imu not in IMU_TARGETS:
        raise UserError(f"--fault {spec!r}: unknown IMU {imu!r}{did_you_mean(imu, tuple(IMU_TARGETS))}; "
                        f"one of {', '.join(IMU_TARGETS)}")
    if colon and kind in FAULT_KINDS and kind not in _PER_IMU:
        raise UserError(f"--fault {spec!r}: {kind} names no IMU (only {' and '.join(_PER_IMU)} do)")
    if kind not in FAULT_KINDS:
        raise UserError(f"--fault: unknown kind {kind!r}{did_you_mean(kind, FAULT_KINDS)}; "
                        f"one of {', '.join(FAULT_KINDS)}")
    try:
        t = float(when)
    except ValueError:
        raise UserError(f"--fault {spec!r}: T must be a number of seconds") from None
    if not (math.isfinite(t) and t >= 0.0):
        raise UserError(f"--fault {spec!r}: T must be finite and >= 0 s")
    return FaultSpec(t, kind, imu)


def apply_due_faults(sitl, t: float, chip_faults: list, kinds: list) -> None:
    """Start every scheduled fault due by t (both lists in time order, consumed from
    the front): (t, chip, Fault) register-level chip faults and FaultSpec kinds."""
    while chip_faults and chip_faults[0][0] <= t:
        _, chip, fault = chip_faults.pop(0)
        sitl.inject_i2c_fault(chip, fault)
    while kinds and kinds[0].t_s <= t:
        f = kinds.pop(0)
        apply_fault(sitl, f.kind, f.imu)


def apply_fault(sitl, kind: str, imu: str = "") -> None:
    """Start fault ``kind`` on ``sitl`` (aerohook.sim.sitl.Sitl) now, on one IMU (``imu``
    "primary" / "fallback") or both; it lasts to the end."""
    chips = [IMU_TARGETS[imu]] if imu else ["lsm", "mpu"]
    if kind == "imu_lost":
        for chip in chips:
            sitl.inject_i2c_fault(chip, Fault.VANISH)
    elif kind == "imu_stuck":
        for chip in chips:
            sitl.imu_frozen |= _FROZEN_BIT[chip]
    elif kind == "i2c_stuck":
        sitl.inject_i2c_fault("lsm", Fault.STUCK_SDA_HARD)  # a port fault: the whole of Wire
    elif kind == "camera_lost":
        sitl.cfg.camera_hz = 0.0
    elif kind == "servo_lost":
        sitl.dxl_silent = True  # what the firmware sends goes nowhere; nothing comes back
    elif kind == "gcs_lost":
        sitl.cfg.gcs_heartbeat_hz = 0.0
    else:
        raise ValueError(f"unknown fault kind {kind!r}")
