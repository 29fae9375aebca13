"""Python side of the firmware sensor drivers (build/host/libah_fw.so, `make fwlib`).

``FwSensors`` loads the library through :func:`aerohook.fw.fwlib.load`, plugs the
C++ register models of firmware/hostlib/chips (through :mod:`aerohook.sim.devices`) into the firmware's
sim I2C HAL (one :class:`~aerohook.sim.devices.i2c_bus.I2cBus` per port: Wire,
Wire1, Wire2) with a cffi callback, and drives the real C++ drivers and the sensor
hub. Time is the library's simulated clock: it moves with :meth:`FwSensors.advance_us`
and by the bus time every transfer costs.

The library holds one instance of each driver and one hub, so only one FwSensors
should be live at a time; creating one resets the clock, faults and callback.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import boards, fwlib
from ..sim.devices.i2c_bus import HalCallback, I2cBus

__all__ = ["FwSensors", "Driver", "Fault", "Kind", "I2cStatus", "CDEF"]

# the C surface, read from the header the library is compiled with
CDEF = fwlib.header_cdef("sensors_api.h")


class Kind:
    LSM6DSOX, LIS3MDL, MPU6050, HMC5883L, QMC5883L, BMP388, BMP180 = range(7)


class Fault:
    """Faults the sim HAL injects between the master and the device simulators."""
    NONE, NAK, VANISH, TIMEOUT, STUCK_SDA, STUCK_SDA_HARD = range(6)


class I2cStatus:
    OK, NAK, TIMEOUT, BUS_STUCK, BAD_ARG = range(5)


# per-kind configuration fields (ah_fw_drv_config a..e) and their defaults
_CONFIG_FIELDS: dict[int, tuple[tuple[str, int], ...]] = {
    Kind.LSM6DSOX: (("odr_code", 8), ("accel_range_g", 16), ("gyro_range_dps", 2000)),
    Kind.LIS3MDL: (("range_gauss", 4), ("perf_mode", 3)),
    Kind.MPU6050: (("accel_range_g", 16), ("gyro_range_dps", 2000), ("dlpf_cfg", 1), ("smplrt_div", 0),
                   ("bypass", 1)),
    Kind.HMC5883L: (("gain_code", 1), ("rate_code", 6), ("avg_code", 0)),
    Kind.QMC5883L: (("range_gauss", 2), ("odr_code", 3), ("osr_code", 0)),
    Kind.BMP388: (("osr_p", 3), ("osr_t", 0), ("iir", 0)),
    Kind.BMP180: (("oss", 3),),
}
_TIMING = ("timeout_us", "stale_us", "retry_us")


@dataclass
class Health:
    transfers: int
    errors: int
    consecutive_failures: int
    last_good_us: int
    last_sample_us: int
    recoveries: int
    reinits: int
    last_status: int
    online: bool
    healthy: bool


def _health(h) -> Health:
    return Health(h.transfers, h.errors, h.consecutive_failures, h.last_good_us, h.last_sample_us, h.recoveries,
                  h.reinits, h.last_status, bool(h.online), bool(h.healthy))


def _vec(a) -> np.ndarray:
    return np.array([a[0], a[1], a[2]], dtype=np.float64)


class FwSensors:
    def __init__(self, path: str | Path | None = None, ports: int = 3) -> None:
        self.ffi, self.lib = fwlib.load(CDEF, path)
        self._board = boards.hold(path)  # the buses and drivers live on the board selected now: keep it
        self.buses = [I2cBus() for _ in range(ports)]
        self._hal = HalCallback(self.ffi, self.lib, self.buses)
        self.raise_pending = self._hal.raise_pending  # re-raise what a simulator raised in the callback
        self.lib.ah_sim_i2c_clear_faults()
        self.lib.ah_sim_set_time_us(0)
        for p in range(ports):
            self.lib.ah_sim_i2c_set_clock(p, 400_000)

    # ---- clock, faults, raw bus access
    @property
    def now_us(self) -> int:
        return int(self.lib.ah_sim_time_us())

    def advance_us(self, us: int) -> None:
        self.lib.ah_sim_advance_us(int(us))

    def set_clock(self, port: int, hz: int) -> None:
        self.lib.ah_sim_i2c_set_clock(port, int(hz))

    def inject(self, port: int, addr: int, fault: int) -> None:
        self.lib.ah_sim_i2c_set_fault(port, addr, fault)

    def clear_faults(self) -> None:
        self.lib.ah_sim_i2c_clear_faults()

    def bus_stats(self, port: int) -> dict[str, int]:
        s = self.ffi.new("ah_sim_i2c_stats *")
        self.lib.ah_sim_i2c_get_stats(port, s)
        return {"transfers": s.transfers, "failures": s.failures, "recoveries": s.recoveries, "busy_us": s.busy_us}

    def transfer(self, port: int, addr: int, tx: bytes, nrx: int, timeout_us: int = 1000) -> tuple[int, bytes]:
        """One raw HAL transfer: (I2cStatus, bytes read)."""
        rx = self.ffi.new("uint8_t[]", max(nrx, 1))
        st = self.lib.ah_sim_i2c_transfer(port, addr, tx, len(tx), rx, nrx, timeout_us)
        self.raise_pending()
        return int(st), bytes(self.ffi.buffer(rx, nrx))

    def recover(self, port: int) -> int:
        return int(self.lib.ah_sim_i2c_recover(port))

    # ---- drivers and hub
    def driver(self, kind: int, port: int, addr: int, **config) -> "Driver":
        return Driver(self, kind, port, addr, **config)

    def bmp180_compensate(self, eeprom: bytes, ut: int, up: int, oss: int) -> tuple[int, int]:
        if len(eeprom) != 22:
            raise ValueError("22 EEPROM bytes expected")
        t, p = self.ffi.new("int32_t *"), self.ffi.new("int32_t *")
        self.lib.ah_fw_bmp180_compensate(eeprom, ut, up, oss, t, p)
        return int(t[0]), int(p[0])

    def bmp388_compensate(self, nvm: bytes, ut: int, up: int) -> tuple[float, float]:
        if len(nvm) != 21:
            raise ValueError("21 NVM bytes expected")
        t, p = self.ffi.new("double *"), self.ffi.new("double *")
        self.lib.ah_fw_bmp388_compensate(nvm, ut, up, t, p)
        return float(t[0]), float(p[0])

    def hub_setup(self, *, lsm_port: int = 0, gy87_port: int = 0, lis_port: int = 0, bmp388_port: int = 0,
                  lsm_addr: int = 0x6A, mpu_addr: int = 0x68, lis_addr: int = 0x1C, bmp388_addr: int = 0x76,
                  R_lsm=None, R_mpu=None, R_lis=None, R_gy87_mag=None, return_hold_us: int = 100_000) -> None:
        c = self.ffi.new("ah_fw_hub_config *")
        c.lsm_port, c.gy87_port, c.lis_port, c.bmp388_port = lsm_port, gy87_port, lis_port, bmp388_port
        c.lsm_addr, c.mpu_addr, c.lis_addr, c.bmp388_addr = lsm_addr, mpu_addr, lis_addr, bmp388_addr
        for name, R in (("R_lsm", R_lsm), ("R_mpu", R_mpu), ("R_lis", R_lis), ("R_gy87_mag", R_gy87_mag)):
            m = np.eye(3) if R is None else np.asarray(R, dtype=np.float64).reshape(3, 3)
            if not np.all(np.isfinite(m)) or not np.allclose(m @ m.T, np.eye(3), atol=1e-9):
                raise ValueError(f"{name} must be a finite rotation matrix")
            getattr(c, name)[0:9] = m.ravel().tolist()
        c.return_hold_us = return_hold_us
        rc = self.lib.ah_fw_hub_setup(c)
        self.raise_pending()
        if rc != 0:
            raise RuntimeError("sensor hub setup rejected its configuration")

    def hub_update(self) -> None:
        self.lib.ah_fw_hub_update()
        self.raise_pending()

    def hub_output(self) -> dict:
        o = self.ffi.new("ah_fw_hub_out *")
        self.lib.ah_fw_hub_output(o)
        sel = lambda s: {"active": s.active, "failovers": s.failovers, "failbacks": s.failbacks,
                         "switches": s.switches, "last_switch_us": s.last_switch_us}
        return {
            "accel": _vec(o.imu.accel), "gyro": _vec(o.imu.gyro), "imu_t_us": o.imu.t_us,
            "field": _vec(o.mag.field), "pressure_pa": o.baro.pressure_pa, "baro_temp_c": o.baro.temp_c,
            "imu_fresh": bool(o.imu_fresh), "mag_fresh": bool(o.mag_fresh), "baro_fresh": bool(o.baro_fresh),
            "gy87_mag": o.gy87_mag, "imu_sel": sel(o.imu_sel), "mag_sel": sel(o.mag_sel),
            "baro_sel": sel(o.baro_sel), "updates": o.updates,
            "lsm_stuck": bool(o.lsm_stuck), "mpu_stuck": bool(o.mpu_stuck), "lsm_ok": bool(o.lsm_ok),
            "mpu_ok": bool(o.mpu_ok),
        }

    def hub_health(self, kind: int) -> Health:
        h = self.ffi.new("ah_fw_health *")
        if self.lib.ah_fw_hub_health(kind, h) != 0:
            raise ValueError(f"unknown driver kind {kind}")
        return _health(h)


class Driver:
    """The library's standalone instance of one driver kind, attached to a port/address."""

    def __init__(self, fw: FwSensors, kind: int, port: int, addr: int, **config) -> None:
        if kind not in _CONFIG_FIELDS:
            raise ValueError(f"unknown driver kind {kind}")
        self.fw, self.kind = fw, kind
        fields = dict(_CONFIG_FIELDS[kind])
        unknown = set(config) - set(fields) - set(_TIMING)
        if unknown:
            raise TypeError(f"unknown configuration {sorted(unknown)} for this driver")
        c = fw.ffi.new("ah_fw_drv_config *")
        for slot, (name, default) in zip("abcde", fields.items()):
            setattr(c, slot, int(config.get(name, default)))
        for name in _TIMING:
            setattr(c, name, int(config.get(name, 0)))
        if fw.lib.ah_fw_drv_attach(kind, port, addr, c) != 0:
            raise ValueError(f"configuration {config} is not one this chip offers")

    def _call(self, fn) -> int:
        r = fn(self.kind)
        self.fw.raise_pending()
        return int(r)

    def begin(self) -> bool:
        return self._call(self.fw.lib.ah_fw_drv_begin) == 1

    def probe(self) -> bool:
        return self._call(self.fw.lib.ah_fw_drv_probe) == 1

    def update(self) -> bool:
        return self._call(self.fw.lib.ah_fw_drv_update) == 1

    def reset(self) -> None:
        self._call(self.fw.lib.ah_fw_drv_reset)

    def health(self) -> Health:
        h = self.fw.ffi.new("ah_fw_health *")
        self.fw.lib.ah_fw_drv_health(self.kind, h)
        return _health(h)

    def lsb(self) -> tuple[float, float]:
        out = self.fw.ffi.new("double[2]")
        if self.fw.lib.ah_fw_drv_lsb(self.kind, out) != 0:
            raise ValueError("this driver has no fixed output LSB")
        return float(out[0]), float(out[1])

    def sample(self) -> dict:
        ffi, lib = self.fw.ffi, self.fw.lib
        if self.kind in (Kind.LSM6DSOX, Kind.MPU6050):
            s = ffi.new("ah_fw_imu *")
            lib.ah_fw_drv_imu(self.kind, s)
            return {"accel": _vec(s.accel), "gyro": _vec(s.gyro), "temp_c": s.temp_c, "t_us": s.t_us,
                    "saturated": bool(s.saturated)}
        if self.kind in (Kind.LIS3MDL, Kind.HMC5883L, Kind.QMC5883L):
            s = ffi.new("ah_fw_mag *")
            lib.ah_fw_drv_mag(self.kind, s)
            return {"field": _vec(s.field), "temp_c": s.temp_c, "t_us": s.t_us, "saturated": bool(s.saturated)}
        s = ffi.new("ah_fw_baro *")
        lib.ah_fw_drv_baro(self.kind, s)
        return {"pressure_pa": s.pressure_pa, "temp_c": s.temp_c, "t_us": s.t_us}
