"""The firmware's MAVLink layer (firmware/src/mavlink) driven from Python through the
firmware host library (``make fwlib``; C surface in firmware/hostlib/capi/mavlink_api.h).

``FwMavlink`` holds one firmware MAVLink node on in-memory links: feed it bytes,
step it with simulated time, take what it transmitted. Tests pair it with pymavlink
(``aerohook.mavlink.dialect``) as the independent other end.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Sequence

import numpy as np

from . import boards, fwlib

__all__ = ["FwMavlink", "LINK_RADIO", "LINK_USB", "LINK_COMPANION", "failsafe_step"]

LINK_RADIO, LINK_USB, LINK_COMPANION = 0, 1, 2
_HEADER = "firmware/hostlib/capi/mavlink_api.h"
_lib_cache: tuple | None = None


def _cdef() -> str:
    return fwlib.header_cdef(Path(_HEADER).name)


def _lib():
    global _lib_cache
    if _lib_cache is None:
        _lib_cache = fwlib.load(_cdef())
    return _lib_cache


class FwMavlink:
    """One firmware MAVLink node with ``len(kinds)`` in-memory links."""

    def __init__(self, kinds: Sequence[int] = (LINK_RADIO, LINK_USB), tx_space: Sequence[int] | None = None,
                 now_us: int = 0):
        self.ffi, self.lib = _lib()
        self._board = boards.hold()  # the parsers' channel state is the selected board's: keep it
        self._mem = self.ffi.new("uint8_t[]", int(self.lib.ah_mavtest_size()))
        self.ctx = self._mem
        self.n_links = len(kinds)
        k = self.ffi.new("int[]", list(kinds))
        sp = self.ffi.new("uint32_t[]", list(tx_space) if tx_space is not None else [0] * self.n_links)
        self.load_result = int(self.lib.ah_mavtest_init(self.ctx, self.n_links, k, sp, now_us))
        if self.load_result < 0:
            raise ValueError("1 to 3 links")
        self._txbuf = self.ffi.new("uint8_t[]", 1 << 17)
        self.inputs = self.ffi.new("ah_mavtest_inputs_t *")
        self.healthy_inputs()

    def healthy_inputs(self) -> None:
        """A vehicle at rest with healthy sensors, a converged estimator and a full battery."""
        i = self.inputs
        bits = 1 | 2 | 4 | 8  # MAV_SYS_STATUS_SENSOR_3D_GYRO | 3D_ACCEL | 3D_MAG | ABSOLUTE_PRESSURE
        i.sensors_present = i.sensors_enabled = i.sensors_healthy = bits
        i.est_converged, i.est_diverged = 1, 0
        i.q = [1.0, 0.0, 0.0, 0.0]
        i.batt_valid, i.batt_v, i.batt_a, i.batt_pct = 1, 16.0, 1.0, 90
        i.accel = [0.0, 0.0, 9.80665]
        i.pressure_hpa, i.baro_temp_c, i.imu_temp_c = 1013.25, 20.0, 30.0
        i.throttle_pct = 0.0
        i.airborne = 0
        self.push_inputs()

    def push_inputs(self) -> None:
        self.lib.ah_mavtest_set_inputs(self.ctx, self.inputs)

    def feed(self, link: int, data: bytes) -> None:
        if self.lib.ah_mavtest_feed(self.ctx, link, data, len(data)) != 0:
            raise ValueError(f"cannot feed {len(data)} bytes to link {link}")

    def update(self, now_us: int) -> None:
        self.lib.ah_mavtest_update(self.ctx, now_us & 0xFFFFFFFF)

    def take_tx(self, link: int, cap: int | None = None) -> bytes:
        """Bytes the node transmitted on ``link`` (at most ``cap``; the rest stays queued)."""
        want = len(self._txbuf) if cap is None else max(0, min(int(cap), len(self._txbuf)))
        n = self.lib.ah_mavtest_take_tx(self.ctx, link, self._txbuf, want)
        return bytes(self.ffi.buffer(self._txbuf, n)) if n else b""

    def reboot(self, now_us: int = 0) -> int:
        return int(self.lib.ah_mavtest_reboot(self.ctx, now_us))

    def outputs(self):
        o = self.ffi.new("ah_mavtest_outputs_t *")
        self.lib.ah_mavtest_outputs(self.ctx, o)
        return o

    def clear_fresh(self) -> None:
        self.lib.ah_mavtest_clear_fresh(self.ctx)

    def counters(self, link: int) -> dict[str, int]:
        c = self.ffi.new("ah_mavtest_counters_t *")
        self.lib.ah_mavtest_counters(self.ctx, link, c)
        return {f: int(getattr(c, f)) for f in dir(c)}

    def send_hil(self, time_usec: int, controls: Sequence[float]) -> None:
        c = np.zeros(16, dtype=np.float32)
        c[: len(controls)] = controls
        self.lib.ah_mavtest_send_hil(self.ctx, time_usec, self.ffi.cast("float *", self.ffi.from_buffer(c)))

    def storage(self):
        """The parameter store's bytes as a writable cffi buffer."""
        n = self.ffi.new("size_t *")
        p = self.lib.ah_mavtest_storage(self.ctx, n)
        return self.ffi.buffer(p, n[0])

    def param(self, name: str) -> float:
        v = float(self.lib.ah_mavtest_param(self.ctx, name.encode()))
        if v == -1e30:
            raise KeyError(name)
        return v


def failsafe_step(state: int, cfg: Sequence[float], inputs: Sequence[float]) -> tuple[int, int, int, int]:
    """The firmware's pure failsafe machine: (action, state, raised, cleared).

    cfg = (hold_s, land_s, batt_low_v, est_ratio); inputs = (now_us, gcs_seen, gcs_last_us,
    armed, airborne, batt_valid, batt_v, diverged, ratio); action 0 none, 1 hold, 2 land, 3 disarm.
    """
    ffi, lib = _lib()
    st = ffi.new("uint8_t *", state)
    raised = ffi.new("uint8_t *")
    cleared = ffi.new("uint8_t *")
    a = lib.ah_mavtest_failsafe(st, ffi.new("double[4]", list(cfg)), ffi.new("double[9]", list(inputs)), raised, cleared)
    return int(a), int(st[0]), int(raised[0]), int(cleared[0])


def failsafe_ext(**fields: float) -> dict[str, int]:
    """The firmware's whole failsafe machine (failsafe.h) for one call: any field of
    ah_mavtest_fs_t by name (config, inputs, state); returns action, state, raised,
    cleared, arm_safe and fence_since_us. Actions: 0 none, 1 hold, 2 land, 3 disarm,
    4 levelled descent."""
    ffi, lib = _lib()
    f = ffi.new("ah_mavtest_fs_t *")
    defaults = {"gcs_hold_us": 5_000_000, "gcs_land_us": 15_000_000, "cam_hold_us": 500_000,
                "cam_land_us": 5_000_000, "fence_hold_us": 2_000_000, "est_ratio_max": 5.0, "landed": 1,
                "batt_v": 16.0, "batt_valid": 1}
    for name, value in {**defaults, **fields}.items():
        setattr(f, name, value)
    lib.ah_mavtest_failsafe_ext(f)
    return {k: int(getattr(f, k)) for k in ("action", "state", "raised", "cleared", "arm_safe", "fence_since_us")}
