"""Lockstep software-in-the-loop: the whole flight application (firmware/src/app,
built into build/host/libah_fw.so by `make fwlib`) flying the simulated world, in
one process.

Each 1 ms step:

1. physical truth of the world (``aerohook.sim.world.World``: plant + ground +
   pallet + wind) -> the C++ register-level chip models (firmware/hostlib/chips, driven
   through ``aerohook.sim.devices``)
   (specific force and body rate -> LSM6DSOX and MPU6050, field -> LIS3MDL and the
   GY-87 HMC5883L, pressure -> BMP388 and BMP180, joint state -> two XH430s);
2. the firmware runs one scheduler pass (``ah_app_advance``): its real drivers read
   those chips over the sim I2C HAL, the estimator, the UAM controller, the XH430
   chain over a simulated RS485 UART, the ESC outputs on a simulated PWM timer and
   the MAVLink node;
3. the PWM pulses go through the ESC input models (arming sequence, pulse decoding)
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
from typing import Any, Callable

import numpy as np

from .. import frames, rotation
from ..fw import boards, fwlib
from ..mavlink import dialect as mavlink_dialect
from .. import params as _params
from ..gcs.client import decode_param, encode_param
from .plant import PlantConfig
from .devices.i2c_bus import HalCallback, I2cBus, finite_vector
from .devices.fast_chips import FastImuChips
from .devices.fast_baro import FastBaros
from .devices.fast_esc import FastEscs
from .devices.fast_xh430 import FastServos
from .sitl_lockstep import Lockstep
from .sitl_pystep import G0, MAG_W, P0_PA, _MAG_W, PythonStep  # noqa: F401  (the constants are public here)
from .sitl_pystep import _camera_pose_ned, _quat_mul, _rotvec_to_quat, _world_to_body  # noqa: F401
from .world import Truth, Wind, World, _truth

__all__ = ["Sitl", "SitlConfig", "CDEF", "LINK_USB", "LINK_COMPANION"]

# the C surfaces, read from the headers the library is compiled with
CDEF = (fwlib.header_cdef("sensors_api.h") + fwlib.header_cdef("app_api.h") + fwlib.header_cdef("instance_api.h")
        + fwlib.header_cdef("lockstep_api.h"))

LINK_USB, LINK_COMPANION = 0, 1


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
    i2c_hz: int = 1_000_000          # Wire at I2C Fast-mode Plus (1 MHz)
    # the World's plant (None: params.toml's); the firmware keeps its compiled-in nominal vehicle
    plant_params: _params.Params | None = None
    # camera faults of the marker camera model (ah_sens_camera): frames lost / the marker's z axis flipped
    camera_p_drop: float = 0.0
    camera_p_flip: float = 0.0
    # the companion's frames arrive this long after their exposure, stamped with it (usec) [s]
    camera_latency_s: float = 0.0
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
    # hears the bus only at its own rate (firmware/hostlib/chips/sim_fast_xh430.cpp)
    servo_start: str = "configured"


# the parameter storage a Sitl with keep_params takes over: the last simulation's ("inst":
# its live board, as an address, while it exists; "image": its bytes once it is freed)
_EEPROM: dict = {"inst": None, "image": None}


def _storage_of(ffi, lib, h) -> bytes:
    """The parameter storage (EEPROM image) of board h."""
    prev = lib.ah_sim_instance_select(h)
    try:
        n = lib.ah_app_storage_image(ffi.NULL, 0)
        buf = ffi.new("uint8_t[]", n)
        lib.ah_app_storage_image(buf, n)
        return bytes(ffi.buffer(buf, n))
    finally:
        lib.ah_sim_instance_select(prev)


def _new_instance(ffi, lib, path: str | Path | None = None):
    """A new board in the firmware library, freed with the Sitl (its EEPROM image kept for
    the next keep_params simulation)."""
    inst = lib.ah_sim_instance_new()
    if inst == ffi.NULL:
        raise MemoryError("the firmware library could not create a simulation instance")

    def free(h) -> None:
        if _EEPROM["inst"] == int(ffi.cast("uintptr_t", h)):
            _EEPROM["image"], _EEPROM["inst"] = _storage_of(ffi, lib, h), None
        lib.ah_sim_instance_free(h)
    return boards.register(ffi, ffi.gc(inst, free), path)


def _enu_to_ned_pose(p_W: np.ndarray, q_WB: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ENU position and FLU->ENU quaternion [w,x,y,z] -> NED position, (roll, pitch, yaw) FRD->NED."""
    return frames.enu_to_ned(p_W), rotation.to_euler(frames.quat_enu_flu_to_ned_frd(q_WB))


_LOADED: dict[str, tuple[Any, Any]] = {}


def _firmware_library(path: str | Path | None) -> tuple[Any, Any]:
    """(ffi, lib) over the firmware library, parsed once per library path: the cdef parse
    (and every type string the steppers cast to) cost about 60 ms of each Sitl's start,
    a campaign's runs paid it each time. Instances stay apart: each Sitl has its own board."""
    key = fwlib.library_key(path)
    if key not in _LOADED:
        _LOADED[key] = fwlib.load(CDEF, key)
    return _LOADED[key]


class Sitl(PythonStep):
    """One firmware instance (the library holds a single application) in lockstep with a World."""

    def __init__(self, config: SitlConfig | None = None, path: str | Path | None = None,
                 on_tx: Callable[[int, bytes, int], None] | None = None) -> None:
        self.cfg = c = config or SitlConfig()
        self.ffi, self.lib = _firmware_library(path)
        # this simulation's own board in the library (clock, buses, chips, firmware): selected
        # now, and again by every call below that steps or reads it
        self._inst = _new_instance(self.ffi, self.lib, path)
        self.lib.ah_sim_instance_select(self._inst)
        for name in ("camera_pos_sigma", "camera_att_sigma", "gyro_sigma", "accel_sigma"):
            v = getattr(c, name)
            if not (math.isfinite(v) and v >= 0.0):  # numpy's normal() refused these before the noise was buffered
                raise ValueError(f"SitlConfig.{name} must be finite and >= 0, got {v!r}")
        self.rng = np.random.default_rng(c.seed)
        self._z = np.empty(0)  # buffered standard normals of self.rng (see _gauss3; the compiled stepper reads it too)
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
        # ---- chips: the C++ register models of firmware/hostlib/chips on this board's Wire (the
        # I2C address plan of docs/sensors.md); the HMC5883L answers only behind the MPU6050's bypass
        self.bus = I2cBus()  # what no C++ chip owns goes to this (empty) bus: not acknowledged
        self._hal = HalCallback(self.ffi, self.lib, [self.bus])  # Wire (port 0) only
        self.raise_pending = self._hal.raise_pending
        self.fast = FastImuChips(path)  # after the callback, which hands every address back to Python
        self.fast.enable(ADDR["lsm"], ADDR["mpu"])
        self.fast.enable_mags(ADDR["lis"], ADDR["hmc"])
        self.lsm, self.mpu, self.lis, self.hmc = self.fast.lsm, self.fast.mpu, self.fast.lis, self.fast.hmc
        self._fast_baro = FastBaros(path)
        self._fast_baro.enable(ADDR["bmp388"], ADDR["bmp180"])
        self.bmp388, self.bmp180 = self._fast_baro.bmp388, self._fast_baro.bmp180
        starts = {"configured": ((1, 2), _BUS_BAUD_CODE), "factory": ((1, 1), 1)}
        if c.servo_start not in starts:
            raise ValueError(f"servo_start must be one of {sorted(starts)}, got {c.servo_start!r}")
        servo_ids, baud_code = starts[c.servo_start]
        # .servos: the C++ chain (table, get, current_command, ...), exchanged once per step
        self.servos = FastServos(servo_ids, path=path)
        self._exchange_raw = self.servos.exchange_raw
        self._servo_current = self.servos.lib.ah_fast_dxl_current
        for s in self.servos.servos:
            s.table[8] = baud_code  # Baud Rate (8)
        self._fast_esc = FastEscs(path=path)  # the four ESC input decoders, one C++ call per step
        self.escs = self._fast_esc.escs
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
        else:  # what the last simulation of this process saved
            last = _EEPROM["inst"]
            img = _storage_of(self.ffi, self.lib, self.ffi.cast("ah_sim_instance_t *", last)) if last else _EEPROM["image"]
            if img is not None:
                self.lib.ah_app_storage_set_image(img, len(img))
        _EEPROM["inst"] = int(self.ffi.cast("uintptr_t", self._inst))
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
        if not (math.isfinite(c.camera_latency_s) and c.camera_latency_s >= 0.0):
            raise ValueError(f"SitlConfig.camera_latency_s must be finite and >= 0, got {c.camera_latency_s!r}")
        self._cam_late: list[tuple[int, bytes]] = []  # (due t_us, frame) while the latency holds them
        self._next_cam_us = 0
        self._next_hb_us = 0
        self._steps = 0
        # sim/sitl_faults.py "imu_stuck": these IMU chips keep their last sample (1 LSM6DSOX, 2 MPU6050)
        self.imu_frozen = 0
        self.dxl_silent = False   # sim/sitl_faults.py "servo_lost": the XH430s stop replying
        self.force_python = False  # True: every step in Python (the reference the compiled spans are tested against)
        self._lockstep = Lockstep(self)
        for name, value in c.params.items():
            self.set_param(name, value)

    # the world's truth after the last step: a compiled span leaves it in the world's struct,
    # and it is copied out of it only when someone reads it (most spans nobody does)
    @property
    def truth(self) -> Truth:
        tr = self._truth
        if tr is None:
            tr = self._truth = _truth(self.world._tr)
        return tr

    @truth.setter
    def truth(self, tr: Truth) -> None:
        self._truth = tr

    def _truth_in_world(self) -> None:
        self._truth = None

    def use(self) -> None:
        """Select this simulation's board in the library (the calls of sitl.lib act on it)."""
        self.lib.ah_sim_instance_select(self._inst)

    # ---- the seeded noise: standard normals drawn from self.rng in blocks, consumed in
    # the order the samples are taken (the same stream as drawing them one call at a time)
    _NOISE_BLOCK = 4096

    def _gauss3(self, sigma: float) -> tuple[float, float, float]:
        z, i = self._z, self._zi
        if i + 3 > len(z):
            z = self._z = np.concatenate((z[i:], self.rng.standard_normal(self._NOISE_BLOCK)))
            i = 0
        self._zi = i + 3
        a, b, c = z[i:i + 3].tolist()
        return sigma * a, sigma * b, sigma * c

    # ---- host-side commands
    def set_setpoint(self, p_W, yaw: float = 0.0) -> None:
        try:
            p = finite_vector(p_W, "setpoint")
        except ValueError:
            raise ValueError("setpoint must be 3 finite numbers and a finite yaw") from None
        if not math.isfinite(yaw):
            raise ValueError("setpoint must be 3 finite numbers and a finite yaw")
        self.use()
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
        self.use()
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
        self.use()
        self.lib.ah_sim_i2c_set_fault(0, ADDR[chip], int(fault))

    def clear_i2c_faults(self) -> None:
        self.lib.ah_sim_i2c_clear_faults()

    def send(self, link: int, msg) -> None:
        """A MAVLink message (pymavlink object packed by its sender) into a firmware link."""
        buf = bytes(msg)
        self.use()
        if self.lib.ah_app_link_feed(link, buf, len(buf)) != len(buf):
            raise RuntimeError("firmware link receive buffer full")

    def arm(self, arm: bool = True, force: bool = False) -> None:
        """MAV_CMD_COMPONENT_ARM_DISARM from the ground station; ``force`` sends param2 = 21196."""
        m = self.gcs.command_long_encode(1, 1, 400, 0, 1.0 if arm else 0.0, 21196.0 if force else 0.0,
                                         0, 0, 0, 0, 0)  # COMPONENT_ARM_DISARM
        self.send(LINK_USB, m.pack(self.gcs))

    # ---- one lockstep step
    def step(self) -> Truth:
        """One lockstep period: chips <- truth, firmware pass, actuators -> world (in compiled
        code, sitl_lockstep.py, whenever the configuration allows it)."""
        if self._lockstep.usable():
            self._lockstep.run(1)
            return self.truth
        self.use()
        if self._lockstep.st.late_n:
            self._lockstep.hand_back()
        return self._step_python()

    def run_steps(self, n: int, events=None, samples=None) -> int:
        """n lockstep periods in compiled spans (sitl_lockstep.Lockstep.run), with setpoint /
        joint-target events at given steps and per-step samples; one Python step at a
        time where the configuration needs Python (then events and samples are not
        supported). Returns the steps done."""
        if self._lockstep.usable():
            return self._lockstep.run(n, events, samples)
        if events is not None or samples is not None:
            raise ValueError("events and samples need the compiled stepper (fast devices, no camera faults)")
        for _ in range(n):
            self.step()
        return n

    def run_for(self, seconds: float, each: Callable[["Sitl"], None] | None = None) -> None:
        n = int(round(seconds * 1e6 / self.cfg.dt_us))
        if each is None:
            self.run_steps(n)
            return
        for _ in range(n):
            each(self)
            self.step()

    def diag_brief(self) -> dict:
        """armed, xi, q_des and joint_ref of ``diag()`` (float64 arrays), at a fraction of its cost:
        what a flight's figures read at 100 Hz."""
        d = self._diag
        self.use()
        self.lib.ah_app_diag(d)
        unpack = self.ffi.unpack
        return {"armed": bool(d.armed), "xi": np.array(unpack(d.xi, 9)), "q_des": np.array(unpack(d.q_des, 4)),
                "joint_ref": np.array(unpack(d.joint_ref, 2)), "failsafe": int(d.failsafe),
                "fs_action": int(getattr(d, "fs_action", 0))}

    def diag(self) -> dict:
        d = self._diag
        self.use()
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
                     "dxl_cycles", "dxl_timeouts", "now_us", "cam_late", "cam_early", "cam_unstamped",
                     "cam_delayed", "imu_switches", "est_relocks", "lsm_stuck", "mpu_stuck"):
            out[name] = int(getattr(d, name))
        out["est_accepted"] = [int(d.est_accepted[i]) for i in range(5)]
        out["est_rejected"] = [int(d.est_rejected[i]) for i in range(5)]
        return out
