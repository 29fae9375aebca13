"""Lockstep software-in-the-loop: the whole flight application (firmware/src/app,
built into build/host/libah_fw.so by `make fwlib`) flying the simulated world, in
one process.

Each 1 ms step:

1. physical truth of the world (``aerohook.sim.world.World``: plant + ground +
   pallet + wind) -> the register-level chip simulators of ``aerohook.sim.devices``
   (specific force and body rate -> LSM6DSOX and MPU6050, field -> LIS3MDL and the
   GY-87 HMC5883L, pressure -> BMP388 and BMP180, joint state -> two XH430s);
2. the firmware runs one scheduler pass (``ah_app_advance``): its real drivers read
   those chips over the sim I2C HAL, the estimator, the UAM controller, the XH430
   chain over a simulated RS485 UART, the ESC outputs on a simulated PWM timer and
   the MAVLink node;
3. the PWM pulses go through ESC input simulators (arming sequence, pulse decoding)
   to throttles, the servos' goal current to joint currents, and the world steps.

The camera (Raspberry Pi) is simulated as VISION_POSITION_ESTIMATE frames on the
companion link, the ground station as HEARTBEATs and commands on the USB link
(pymavlink, project dialect). Everything random comes from one seeded generator, so
a run is deterministic for a seed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..core import ffi as _core
from .. import frames, rotation
from ..fw import fwlib
from ..mavlink import dialect as mavlink_dialect
from .. import params as _params
from ..gcs.client import decode_param, encode_param
from .plant import PlantConfig
from .devices.bmp180 import Bmp180
from .devices.bmp388 import Bmp388
from .devices.esc import EscSim
from .devices.hmc5883l import Hmc5883l
from .devices.i2c_bus import HalCallback, I2cBus, finite_vector
from .devices.lis3mdl import Lis3mdl
from .devices.lsm6dsox import Lsm6dsox
from .devices.mpu6050 import Mpu6050
from .devices.xh430 import XH430, Rs485Bus
from .devices.xh430_line import Xh430Line
from .devices.fast_chips import FastImuChips
from .devices.fast_baro import FastBaros
from .devices.fast_esc import FastEscs
from .devices.fast_xh430 import FastServos
from .world import Truth, Wind, World

__all__ = ["Sitl", "SitlConfig", "CDEF", "LINK_USB", "LINK_COMPANION"]

# the C surfaces, read from the headers the library is compiled with
CDEF = fwlib.header_cdef("sensors_api.h") + fwlib.header_cdef("app_api.h")

LINK_USB, LINK_COMPANION = 0, 1
G0 = 9.80665
P0_PA = 101325.0
# Earth field in {W} ENU [T]: the estimator's reference direction (ah_est_default_params), 0.47 gauss
MAG_W = np.array([0.0, 0.2e-4, -0.43e-4])
_MAG_W = tuple(MAG_W.tolist())


def _world_to_body(q: list[float], v_W: tuple[float, float, float]) -> tuple[float, float, float]:
    """R(q)^T v_W for a quaternion [w, x, y, z] (normalised here, as scipy's from_quat does), in plain floats."""
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    r10, r11, r12 = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    r20, r21, r22 = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    a, b, c = v_W
    return r00 * a + r10 * b + r20 * c, r01 * a + r11 * b + r21 * c, r02 * a + r12 * b + r22 * c


_TUNABLES: dict[str, dict] = {}


def _tunables() -> dict[str, dict]:
    """params.toml's [[tunable]] entries by name (read once)."""
    if not _TUNABLES:
        _TUNABLES.update({t["name"]: t for t in _params.default()["tunable"]})
    return _TUNABLES


_BUS_BAUD_CODE = 6  # Baud Rate code of the firmware's 4 Mbps bus (params.toml [servo] bus_baud)

ADDR = {"lsm": 0x6A, "mpu": 0x68, "lis": 0x1C, "bmp388": 0x76, "bmp180": 0x77, "hmc": 0x1E}


@dataclass
class SitlConfig:
    seed: int = 0
    dt_us: int = 1000
    battery_v: float = 16.0          # the pack voltage the ADC would read (params: battery_nominal)
    start_on_ground: bool = True     # else: start in hover at hover_z
    hover_z: float = 1.0
    camera_hz: float = 30.0
    camera_pos_sigma: float = 0.003  # [m]
    camera_att_sigma: float = 0.002  # [rad]
    gyro_sigma: float = 0.002        # per sample [rad/s]
    accel_sigma: float = 0.03        # per sample [m/s^2]
    # constant sensor errors of the simulated chips (FLU): what calibration must find
    gyro_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)     # [rad/s]
    accel_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)    # [m/s^2]
    mag_hard_iron: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [T]
    gcs_heartbeat_hz: float = 1.0
    wind: Wind = field(default_factory=Wind)
    state_source: str = "estimator"  # or "truth" (external state = world truth)
    i2c_hz: int = 1_000_000          # Fast-mode Plus on Wire (HARDWARE.md)
    # LSM6DSOX, MPU6050, LIS3MDL and HMC5883L as C++ models on the sim bus (devices/fast_chips.py, proven
    # byte for byte against the Python simulators by tests/test_sitl_fast_chips.py); False: the Python ones
    fast_chips: bool = True
    # the four ESC input decoders in one C++ call per step (devices/fast_esc.py); False: devices/esc.py
    fast_esc: bool = True
    # BMP388 and BMP180 as C++ models on the sim bus (devices/fast_baro.py, proven byte for byte
    # by tests/test_sitl_fast_baro.py); False: the Python ones
    fast_baro: bool = True
    # the two XH430s and Sitl._exchange_dxl as one C++ call per step (devices/fast_xh430.py, proven
    # byte for byte by tests/test_sitl_fast_xh430.py); False: devices/xh430.py on an Rs485Bus
    fast_servos: bool = True
    # the World's plant (None: params.toml's); the firmware keeps its compiled-in nominal vehicle
    plant_params: _params.Params | None = None
    # camera faults of the marker camera model (ah_sens_camera): frames lost / the marker's z axis flipped
    camera_p_drop: float = 0.0
    camera_p_flip: float = 0.0
    # the firmware controller's feed-forward bits (AH_UAM_FF_BASE 1 | AH_UAM_FF_JOINT 2); None: as set up (both)
    feedforward: int | None = None
    # firmware parameters (params.toml [[tunable]] names) set over MAVLink PARAM_SET before the
    # first step, as a ground station would (each accepted value is checked in its PARAM_VALUE echo)
    params: dict[str, float] = field(default_factory=dict)
    # how the firmware came up: "power_on", or "watchdog" (the ESC outputs stay locked at
    # minimum until a force-arm, esc_output.h)
    reset_cause: str = "power_on"
    # the firmware's parameter storage (its EEPROM) outlives reboots of one Sitl; a new Sitl
    # starts from the defaults unless keep_params (then it finds what the last one saved)
    keep_params: bool = False
    # the two XH430s at power-on: "configured" (IDs 1 and 2 at the firmware's bus rate, Baud
    # Rate code 6 = 4 Mbps, as `aerohook servo setup` leaves them) or "factory" (both ID 1 at
    # 57,600 bps, out of the box: the firmware's boot probe finds and reports them). A servo
    # hears the bus only at its own rate (devices/xh430_line.py)
    servo_start: str = "configured"


def _enu_to_ned_pose(p_W: np.ndarray, q_WB: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ENU position and FLU->ENU quaternion [w,x,y,z] -> NED position, (roll, pitch, yaw) FRD->NED."""
    return frames.enu_to_ned(p_W), rotation.to_euler(frames.quat_enu_flu_to_ned_frd(q_WB))


_CAMERA_COV = [float("nan")] + [0.0] * 20  # "covariance unknown" (MAVLink: NaN in the first element)


def _quat_mul(a, b) -> tuple[float, float, float, float]:
    """Hamilton product a b of quaternions [w, x, y, z]."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def _rotvec_to_quat(v) -> tuple[float, float, float, float]:
    """Unit quaternion [w, x, y, z] of the rotation vector v [rad] (series near zero, as scipy)."""
    x, y, z = v
    th = math.sqrt(x * x + y * y + z * z)
    k = 0.5 - th * th / 48.0 + th ** 4 / 3840.0 if th <= 1e-3 else math.sin(0.5 * th) / th
    return math.cos(0.5 * th), k * x, k * y, k * z


def _camera_pose_ned(p_W, q_WB) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """_enu_to_ned_pose in plain floats: ENU position and FLU->ENU quaternion [w,x,y,z] ->
    NED position, (roll, pitch, yaw) of FRD->NED (R_ned = T_W R T_B, ZYX Euler angles)."""
    w, x, y, z = q_WB
    n2 = w * w + x * x + y * y + z * z
    r00 = 1.0 - 2.0 * (y * y + z * z) / n2
    r10 = 2.0 * (x * y + z * w) / n2
    r20, r21 = 2.0 * (x * z - y * w) / n2, 2.0 * (y * z + x * w) / n2
    r22 = 1.0 - 2.0 * (x * x + y * y) / n2
    # R_ned: rows (R[1], R[0], -R[2]) times columns (1, -1, -1)
    yaw = math.atan2(r00, r10)
    pitch = math.asin(max(-1.0, min(1.0, r20)))
    roll = math.atan2(r21, r22)
    return (p_W[1], p_W[0], -p_W[2]), (roll, pitch, yaw)


class Sitl:
    """One firmware instance (the library holds a single application) in lockstep with a World."""

    def __init__(self, config: SitlConfig | None = None, path: str | Path | None = None,
                 on_tx: Callable[[int, bytes, int], None] | None = None) -> None:
        self.cfg = c = config or SitlConfig()
        self.ffi, self.lib = fwlib.load(CDEF, path)
        for name in ("camera_pos_sigma", "camera_att_sigma", "gyro_sigma", "accel_sigma"):
            v = getattr(c, name)
            if not (math.isfinite(v) and v >= 0.0):  # numpy's normal() refused these before the noise was buffered
                raise ValueError(f"SitlConfig.{name} must be finite and >= 0, got {v!r}")
        self.rng = np.random.default_rng(c.seed)
        self._z: list[float] = []  # buffered standard normals of self.rng (see _gauss3)
        self._zi = 0
        self.on_tx = on_tx  # (link, bytes, t_us) for everything the firmware transmits
        # ---- world
        self.world = World(params=c.plant_params, config=PlantConfig(joint_input="current"), wind=c.wind,
                           seed=c.seed)
        if c.start_on_ground:
            self.world.place_on_ground()
        else:
            self.world.set_state([0.0, 0.0, c.hover_z, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        self.throttle = np.zeros(4)
        self.joint_current = np.zeros(2)
        self.truth: Truth = self.world.truth()
        # ---- chips (HARDWARE.md address plan, all on Wire)
        self.bus = I2cBus()
        self.fast = FastImuChips(path) if c.fast_chips else None
        if self.fast is None:
            self.lsm = self.bus.attach(Lsm6dsox(ADDR["lsm"]))
            self.mpu = self.bus.attach(Mpu6050(ADDR["mpu"]))
        else:  # views of the C++ chips (regs, ptr, bypass) in their place
            self.lsm, self.mpu = self.fast.lsm, self.fast.mpu
        self.lis = self.bus.attach(Lis3mdl(ADDR["lis"])) if self.fast is None else self.fast.lis
        self._fast_baro = FastBaros(path) if c.fast_baro else None
        if self._fast_baro is None:
            self.bmp388 = self.bus.attach(Bmp388(ADDR["bmp388"]))
            self.bmp180 = self.bus.attach(Bmp180(ADDR["bmp180"]))
        else:  # views of the C++ chips in their place
            self.bmp388, self.bmp180 = self._fast_baro.bmp388, self._fast_baro.bmp180
        mpu = self.mpu
        if self.fast is None:
            self.hmc = self.bus.attach(Hmc5883l(ADDR["hmc"]), gate=lambda: mpu.bypass)
        else:  # the C++ HMC5883L is gated by the C++ MPU6050's bypass itself
            self.hmc = self.fast.hmc
        starts = {"configured": ((1, 2), _BUS_BAUD_CODE), "factory": ((1, 1), 1)}
        if c.servo_start not in starts:
            raise ValueError(f"servo_start must be one of {sorted(starts)}, got {c.servo_start!r}")
        servo_ids, baud_code = starts[c.servo_start]
        if c.fast_servos:  # .servos: views of the C++ servos (table, get, current_command, ...)
            self.servos = FastServos(servo_ids, path=path)
            self._exchange_raw = self.servos.exchange_raw
            self._servo_current = self.servos.lib.ah_fast_dxl_current
        else:
            self.servos = Rs485Bus([XH430(i) for i in servo_ids])
            self._exchange_raw = None
        for s in self.servos.servos:
            s.table[8] = baud_code
        self._line = Xh430Line(self.servos.servos)
        self.escs = [EscSim() for _ in range(4)]
        self._fast_esc = FastEscs(self.escs, path) if c.fast_esc else None
        if self._fast_esc is not None:  # views of the C++ decoders (armed, rejected, throttle()) in their place
            self.escs = self._fast_esc.escs
        self._hal = HalCallback(self.ffi, self.lib, [self.bus])  # Wire (port 0) only
        self.raise_pending = self._hal.raise_pending
        if self.fast is not None:  # after the callback (which hands every address back to Python)
            self.fast.enable(ADDR["lsm"], ADDR["mpu"])
            self.fast.enable_mags(ADDR["lis"], ADDR["hmc"])
        if self._fast_baro is not None:
            self._fast_baro.enable(ADDR["bmp388"], ADDR["bmp180"])
        self.lib.ah_sim_i2c_clear_faults()
        self.lib.ah_sim_i2c_reset_counters()  # the buses outlive a Sitl in this process
        for port in range(3):
            self.lib.ah_sim_i2c_set_clock(port, c.i2c_hz)
        # ---- MAVLink peers
        self.mavmod = mavlink_dialect.load()
        self.gcs = self.mavmod.MAVLink(None, srcSystem=255, srcComponent=190)
        self.pi = self.mavmod.MAVLink(None, srcSystem=1, srcComponent=197)  # MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY
        self.gcs_rx = self.mavmod.MAVLink(None)
        self.gcs_rx.robust_parsing = True
        self.received: list = []          # messages the firmware sent on the USB link (parsed)
        self.keep_messages = False
        self._tx = self.ffi.new("uint8_t[]", 1 << 17)
        self._diag = self.ffi.new("ah_app_diag_t *")
        # ---- firmware
        self.t_us = 0
        self.lib.ah_sim_set_time_us(0)
        if not c.keep_params:
            self.lib.ah_app_storage_clear()
        causes = {"power_on": 0, "watchdog": 1}
        if c.reset_cause not in causes:
            raise ValueError(f"reset_cause must be one of {sorted(causes)}, got {c.reset_cause!r}")
        self.setup_ok = bool(self.lib.ah_app_create(0, causes[c.reset_cause]))
        self.raise_pending()
        self.lib.ah_app_set_battery(c.battery_v)
        if c.state_source == "truth":
            self.lib.ah_app_set_state_source(1)
        elif c.state_source != "estimator":
            raise ValueError(f"state_source must be 'estimator' or 'truth', got {c.state_source!r}")
        if c.feedforward is not None:
            if not isinstance(c.feedforward, int) or not 0 <= c.feedforward <= 3:
                raise ValueError(f"SitlConfig.feedforward must be None or bits in 0..3, got {c.feedforward!r}")
            self.lib.ah_app_set_feedforward(c.feedforward)
        self._cam = self._camera_fault_model(c)
        self.camera_frames = {"sent": 0, "dropped": 0, "flipped": 0}
        self._next_cam_us = 0
        self._next_hb_us = 0
        self._steps = 0
        self.imu_frozen = False  # sim/sitl_faults.py "imu_stuck": the IMU chips keep their last sample
        for name, value in c.params.items():
            self.set_param(name, value)

    # ---- the seeded noise: standard normals drawn from self.rng in blocks, consumed in
    # the order the samples are taken (the same stream as drawing them one call at a time)
    _NOISE_BLOCK = 4096

    def _gauss3(self, sigma: float) -> tuple[float, float, float]:
        z, i = self._z, self._zi
        if i + 3 > len(z):
            z = self._z = z[i:] + self.rng.standard_normal(self._NOISE_BLOCK).tolist()
            i = 0
        self._zi = i + 3
        return sigma * z[i], sigma * z[i + 1], sigma * z[i + 2]

    # ---- host-side commands
    def set_setpoint(self, p_W, yaw: float = 0.0) -> None:
        try:
            p = finite_vector(p_W, "setpoint")
        except ValueError:
            raise ValueError("setpoint must be 3 finite numbers and a finite yaw") from None
        if not math.isfinite(yaw):
            raise ValueError("setpoint must be 3 finite numbers and a finite yaw")
        self.lib.ah_app_set_setpoint(p, float(yaw))

    def set_joint_target(self, theta) -> None:
        if isinstance(theta, np.ndarray) and theta.shape != (2,):
            raise ValueError("joint target must be 2 finite numbers")
        try:
            a, b = theta
            th = (float(a), float(b))
        except (TypeError, ValueError):
            raise ValueError("joint target must be 2 finite numbers") from None
        if not (math.isfinite(th[0]) and math.isfinite(th[1])):
            raise ValueError("joint target must be 2 finite numbers")
        self.lib.ah_app_set_joint_target(th)

    def set_param(self, name: str, value: float, timeout_ms: int = 50) -> float:
        """PARAM_SET from the ground station, the lockstep running until its PARAM_VALUE
        echo (at most ``timeout_ms`` of simulated time); the value the
        firmware now holds. ValueError for an unknown name or a refused value (the firmware
        echoes the unchanged value and says why in a STATUSTEXT)."""
        tun = _tunables()
        if name not in tun:
            raise ValueError(f"unknown parameter {name!r} (params.toml [[tunable]])")
        kind = tun[name]["type"]
        d = self.mavmod
        ptype = {"real32": d.MAV_PARAM_TYPE_REAL32, "int32": d.MAV_PARAM_TYPE_INT32,
                 "uint8": d.MAV_PARAM_TYPE_UINT8}[kind]
        if not math.isfinite(float(value)):
            raise ValueError(f"{name}: value must be finite")
        wire = encode_param(value if kind == "real32" else int(value), ptype, d)  # integers byte-wise
        m = self.gcs.param_set_encode(1, 1, name.encode(), wire, ptype)
        self.send(LINK_USB, m.pack(self.gcs))
        keep, self.keep_messages = self.keep_messages, True
        start = len(self.received)
        try:
            for _ in range(int(round(timeout_ms * 1000 / self.cfg.dt_us))):
                self.step()  # the world goes on with whatever the firmware commands
                for msg in self.received[start:]:
                    if msg.get_type() == "PARAM_VALUE" and msg.param_id.rstrip("\x00") == name:
                        got = decode_param(msg, d)
                        if abs(float(got) - float(value)) > 1e-6 * max(1.0, abs(float(value))):
                            raise ValueError(f"{name} = {value!r} refused by the firmware (holds {got!r})")
                        return float(got)
        finally:
            self.keep_messages = keep
            if not keep:
                del self.received[start:]
        raise RuntimeError(f"no PARAM_VALUE echo for {name} within {timeout_ms} ms")

    def reboot(self) -> None:
        """MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN (param1 = 1) from the ground station: the firmware
        ACKs it (disarmed only) and comes up again at the next step, parameters kept."""
        m = self.gcs.command_long_encode(1, 1, 246, 0, 1.0, 0, 0, 0, 0, 0, 0)
        self.send(LINK_USB, m.pack(self.gcs))

    def reboots(self) -> int:
        """Firmware reboots since this Sitl started (ah_app_reboots)."""
        return int(self.lib.ah_app_reboots())

    def inject_i2c_fault(self, chip: str, fault: int) -> None:
        """A sim-HAL fault (aerohook.fw.sensors.Fault) on one chip of Wire."""
        self.lib.ah_sim_i2c_set_fault(0, ADDR[chip], int(fault))

    def clear_i2c_faults(self) -> None:
        self.lib.ah_sim_i2c_clear_faults()

    def send(self, link: int, msg) -> None:
        """A MAVLink message (pymavlink object packed by its sender) into a firmware link."""
        buf = bytes(msg)
        if self.lib.ah_app_link_feed(link, buf, len(buf)) != len(buf):
            raise RuntimeError("firmware link receive buffer full")

    def arm(self, arm: bool = True, force: bool = False) -> None:
        """MAV_CMD_COMPONENT_ARM_DISARM from the ground station; ``force`` sends param2 = 21196."""
        m = self.gcs.command_long_encode(1, 1, 400, 0, 1.0 if arm else 0.0, 21196.0 if force else 0.0,
                                         0, 0, 0, 0, 0)  # COMPONENT_ARM_DISARM
        self.send(LINK_USB, m.pack(self.gcs))

    # ---- one lockstep step
    def _set_chips(self, tr: Truth) -> None:
        c = self.cfg
        if self.imu_frozen:
            return self._set_slow_chips(tr)
        sf, om = tr.specific_force_B.tolist(), tr.omega_B.tolist()
        nx, ny, nz = self._gauss3(c.accel_sigma)
        ba, bg = c.accel_bias, c.gyro_bias
        f = (sf[0] + nx + ba[0], sf[1] + ny + ba[1], sf[2] + nz + ba[2])
        nx, ny, nz = self._gauss3(c.gyro_sigma)
        w = (om[0] + nx + bg[0], om[1] + ny + bg[1], om[2] + nz + bg[2])
        if self.fast is not None:  # one C call for both chips
            if self.fast.set_truth_raw(*f, *w):
                raise ValueError(f"specific_force and rate must be finite, got {f!r}, {w!r}")
        else:
            self.lsm.set_truth(specific_force=f, rate=w)
            self.mpu.set_truth(specific_force=f, rate=w)
        self._set_slow_chips(tr)

    def _set_slow_chips(self, tr: Truth) -> None:
        """Magnetometers and barometers, at their output rates (every 5th step)."""
        c = self.cfg
        if self._steps % 5 == 0:  # the chips' own output rates are <= 200 Hz for field and pressure
            m_B = _world_to_body(tr.xi[3:7].tolist(), _MAG_W)
            hi = c.mag_hard_iron
            if hi != (0.0, 0.0, 0.0):
                m_B = (m_B[0] + hi[0], m_B[1] + hi[1], m_B[2] + hi[2])
            if self.fast is not None:
                if self.fast.set_field_raw(*m_B):
                    raise ValueError(f"field must be finite, got {m_B!r}")
            else:
                self.lis.set_truth(field=m_B)
                self.hmc.set_truth(field=m_B)
            h = tr.xi[2]
            p = P0_PA * (1.0 - 2.25577e-5 * h) ** 5.25588
            if self._fast_baro is not None:  # one C call for both
                if self._fast_baro.set_truth_raw(p, 25.0):
                    raise ValueError(f"pressure must be finite, got {p!r}")
            else:
                self.bmp388.set_truth(pressure_pa=p, temp_c=25.0)
                self.bmp180.set_truth(pressure_pa=p, temp_c=25.0)

    def _camera(self, tr: Truth) -> None:
        c = self.cfg
        if c.camera_hz <= 0 or self.t_us < self._next_cam_us:
            return
        self._next_cam_us += int(round(1e6 / c.camera_hz))
        xi = tr.xi.tolist()
        if self._cam is not None:  # faults on: the frame goes through the camera model
            pose = self._camera_through_model(xi)
            if pose is None:
                return
            p, q = pose
        else:
            nx, ny, nz = self._gauss3(c.camera_pos_sigma)
            p = (xi[0] + nx, xi[1] + ny, xi[2] + nz)
            # the measured attitude: the truth composed with a small rotation (body side)
            q = _quat_mul(xi[3:7], _rotvec_to_quat(self._gauss3(c.camera_att_sigma)))
        self.camera_frames["sent"] += 1
        p_ned, rpy = _camera_pose_ned(p, q)
        m = self.pi.vision_position_estimate_encode(self.t_us, *p_ned, *rpy, _CAMERA_COV, 0)
        self.send(LINK_COMPANION, m.pack(self.pi))

    @staticmethod
    def _camera_fault_model(c: SitlConfig):
        """The shared_c marker camera model (ah_sens_camera) when a camera fault is on, else None
        (the fault-free frames keep the noise stream of before). The Pi knows the nominal extrinsics."""
        for name in ("camera_p_drop", "camera_p_flip"):
            v = getattr(c, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 <= v <= 1.0):
                raise ValueError(f"SitlConfig.{name} must be a probability in [0, 1], got {v!r}")
        if c.camera_p_drop == 0.0 and c.camera_p_flip == 0.0:
            return None
        ffi, lib = _core.ffi, _core.lib
        m = ffi.new("ah_cam_model_t *")
        vehicle = _params.default().to_c()
        lib.ah_sens_default_cam(vehicle, m)  # marker at the origin of {W}, level
        m.pos_sigma, m.att_sigma = c.camera_pos_sigma, c.camera_att_sigma
        m.p_drop, m.p_flip = float(c.camera_p_drop), float(c.camera_p_flip)
        rng = ffi.new("ah_rng_t *")
        lib.ah_rng_seed(rng, (int(c.seed) ^ 0xCA3E7A) & 0xFFFFFFFFFFFFFFFF)  # its own stream, seeded by the run
        bufs = [ffi.new("double[3]"), ffi.new("double[4]"), ffi.new("double[3]"), ffi.new("double[4]")]
        return m, rng, bufs, tuple(m.camera_pos_B), tuple(m.camera_q_BC)

    def _camera_through_model(self, xi: list[float]):
        """The body pose the Pi computes from one camera frame (None: frame lost): the model's
        camera pose {C} in {W}, taken back through the extrinsics (q_WB = q_WC q_BC^-1, p = p_WC - R_WB r_C)."""
        m, rng, (p_W, q_WB, p_WC, q_WC), r_C, q_BC = self._cam
        for i in range(3):
            p_W[i] = xi[i]
        for i in range(4):
            q_WB[i] = xi[3 + i]
        res = _core.lib.ah_sens_camera(m, rng, p_W, q_WB, p_WC, q_WC)
        if res == _core.lib.AH_CAM_DROPPED:
            self.camera_frames["dropped"] += 1
            return None
        if res == _core.lib.AH_CAM_FLIPPED:
            self.camera_frames["flipped"] += 1
        q = _quat_mul(tuple(q_WC), (q_BC[0], -q_BC[1], -q_BC[2], -q_BC[3]))
        lever = _world_to_body((q[0], -q[1], -q[2], -q[3]), r_C)  # R(q) r_C
        return (p_WC[0] - lever[0], p_WC[1] - lever[1], p_WC[2] - lever[2]), q

    def _gcs(self) -> None:
        if self.cfg.gcs_heartbeat_hz <= 0 or self.t_us < self._next_hb_us:
            return
        self._next_hb_us += int(round(1e6 / self.cfg.gcs_heartbeat_hz))
        m = self.gcs.heartbeat_encode(6, 8, 0, 0, 0)  # MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID
        self.send(LINK_USB, m.pack(self.gcs))

    def _exchange_dxl(self) -> None:
        if self._exchange_raw is not None:  # all of the below in C++
            xi, nu = self.truth.xi, self.truth.nu
            if self._exchange_raw(xi[7], xi[8], nu[6], nu[7], self.t_us * 1e-6) < 0:
                self.servos.exchange((xi[7], xi[8]), (nu[6], nu[7]), self.t_us * 1e-6)  # raises, saying why
            return
        n = self.lib.ah_app_dxl_take_wire(self._tx, 1 << 17)
        if not n:
            return
        sent = bytes(self.ffi.buffer(self._tx, n))
        tr = self.truth
        for s, k in zip(self.servos.servos, range(2)):
            s.set_joint(float(tr.xi[7 + k]), float(tr.nu[6 + k]), time_s=self.t_us * 1e-6)
        baud = self.lib.ah_app_dxl_baud()
        now = self.lib.ah_sim_time_us()
        for start, data in self._line.transmit(sent, baud):
            self.lib.ah_app_dxl_push_rx(data, len(data), (now + int(start)) & 0xFFFFFFFF)

    def _drain_links(self) -> None:
        for link in (LINK_USB, LINK_COMPANION):
            n = self.lib.ah_app_link_take_tx(link, self._tx, 1 << 17)
            if not n:
                continue
            data = bytes(self.ffi.buffer(self._tx, n))
            if self.on_tx is not None:
                self.on_tx(link, data, self.t_us)
            if link == LINK_USB and self.keep_messages:
                self.received.extend(self.gcs_rx.parse_buffer(data) or [])

    def step(self) -> Truth:
        """One lockstep period: chips <- truth, firmware pass, actuators -> world."""
        c = self.cfg
        tr = self.truth
        self._set_chips(tr)
        self._camera(tr)
        self._gcs()
        if c.state_source == "truth":
            self.lib.ah_app_set_external_state(tr.xi.tolist(), tr.nu.tolist())
        t0 = self.lib.ah_sim_time_us()
        # the pass runs at the start of the period; the servos answer what it sent
        # while the rest of the period elapses
        self.lib.ah_app_advance(min(100, c.dt_us))
        self.raise_pending()
        self._exchange_dxl()
        spent = (self.lib.ah_sim_time_us() - t0) & 0xFFFFFFFF
        if spent < c.dt_us:
            self.lib.ah_app_advance(c.dt_us - spent)
            self.raise_pending()
        self._drain_links()
        # actuators: PWM pins -> ESC input decoders; servo goal current -> joint current
        t_s = self.t_us * 1e-6
        pulse_us = self.lib.ah_app_pwm_pulse_us
        throttle = self.throttle
        if self._fast_esc is not None:
            throttle[:] = self._fast_esc.step(t_s)
        else:
            for k, esc in enumerate(self.escs):
                esc.pulse(float(pulse_us(k)), t_s)
                throttle[k] = esc.throttle()
        current = self.joint_current
        if self._exchange_raw is not None:
            cur = self._servo_current
            current[0], current[1] = cur(0), cur(1)
        else:
            for k, s in enumerate(self.servos.servos):
                current[k] = s.current_command()
        self.truth = self.world.step(c.dt_us * 1e-6, throttle, current, battery_v=c.battery_v)
        self.t_us += c.dt_us
        self._steps += 1
        return self.truth

    def run_for(self, seconds: float, each: Callable[["Sitl"], None] | None = None) -> None:
        for _ in range(int(round(seconds * 1e6 / self.cfg.dt_us))):
            if each is not None:
                each(self)
            self.step()

    def diag_brief(self) -> dict:
        """armed, xi, q_des and joint_ref of ``diag()`` (float64 arrays), at a fraction of its cost:
        what a flight's figures read at 100 Hz."""
        d = self._diag
        self.lib.ah_app_diag(d)
        unpack = self.ffi.unpack
        return {"armed": bool(d.armed), "xi": np.array(unpack(d.xi, 9)), "q_des": np.array(unpack(d.q_des, 4)),
                "joint_ref": np.array(unpack(d.joint_ref, 2)), "failsafe": int(d.failsafe),
                "fs_action": int(getattr(d, "fs_action", 0))}

    def diag(self) -> dict:
        d = self._diag
        self.lib.ah_app_diag(d)
        unpack = self.ffi.unpack
        arr = lambda a, n: np.array(unpack(a, n), dtype=np.float64)
        out = {name: arr(getattr(d, name), n) for name, n in
               (("xi", 9), ("nu", 8), ("pos_std", 3), ("att_std", 3), ("throttle_ctrl", 4), ("throttle_cmd", 4),
                ("pulse_us", 4), ("joint_torque_cmd", 2), ("joint_pos", 2), ("joint_vel", 2), ("q_des", 4), ("joint_ref", 2))}
        for name in ("armed", "converged", "airborne"):
            out[name] = bool(getattr(d, name))
        for name in ("mode", "failsafe", "esc_forced_min", "chain_phase", "imu_source", "mag_source", "baro_source",
                     "est_faults", "passes", "imu_samples", "predicts", "predict_rejected", "control_steps",
                     "control_errors", "mag_updates", "baro_updates", "camera_updates", "encoder_updates",
                     "est_gated", "est_invalid", "late_passes", "imu_failovers", "mag_failovers", "baro_failovers",
                     "dxl_cycles", "dxl_timeouts", "now_us"):
            out[name] = int(getattr(d, name))
        out["est_accepted"] = [int(d.est_accepted[i]) for i in range(5)]
        out["est_rejected"] = [int(d.est_rejected[i]) for i in range(5)]
        return out
