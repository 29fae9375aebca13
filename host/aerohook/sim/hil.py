"""Hardware in the loop: the simulated world against a real (or SITL) firmware over a
serial link, PX4-style lockstep on time_usec.

The firmware runs on the Teensy (or as the SITL process with ``--serial``); this
process owns the physics and the clock. Per step k at ``rate_hz`` (default 1 kHz,
the firmware's main-loop and the world's integration period):

1. sensors from the world's truth after step k-1 (``ah_sens_*`` noise models with a
   seeded RNG: IMU white noise + bias walk, magnetometer, barometer, encoders),
   converted FLU -> FRD at the boundary (``aerohook.frames``);
2. ``AH_HIL_JOINT_SENSOR`` then ``HIL_SENSOR`` with the same ``time_usec`` (the joint
   frame first, so it is there when the sensor frame triggers the firmware's step);
   every ``camera_hz`` period before them the companion camera's pose
   (``VISION_POSITION_ESTIMATE``, NED / FRD, truth + noise, unstamped: this clock is not
   the firmware's), the position aiding the estimator needs to converge and arm;
3. wait for the ``HIL_ACTUATOR_CONTROLS`` whose ``time_usec`` equals it (up to
   ``step_timeout_s``; a timeout is a missed step: the last controls are held, and a
   reply that comes later is counted as late, never used);
4. controls[0..3] (0..1) -> throttles 0..100 %, controls[4..5] (-1..1) -> Dynamixel
   goal currents (x the XH430 Current Limit, 1.74 A); the world steps 1/rate_hz.

No answer at all for ``lost_after_s``, or the serial device failing (unplugged, the
SITL process gone), stops the run with ``HilLinkLost``; the summary and the tlog
written so far stay. ``HilError`` carries the messages a user acts on: port missing
or busy, no heartbeat in 5 s, bytes but no MAVLink (wrong baud), HIL_ENABLE refused.
"""
from __future__ import annotations

import errno
import json
import math
import struct
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .. import frames, params as _params
from ..mavlink import dialect as mavlink_dialect
from ..core.ffi import ffi, lib
from .plant import PlantConfig
from ..mavlink.tlog import TlogWriter
from .world import Truth, World

__all__ = ["HilConfig", "HilBridge", "HilError", "HilLinkLost", "open_port", "JOINT_CURRENT_FULL_A"]

# controls[4..5] = +-1 is the XH430's Current Limit (XH430 e-Manual control table: 648 x 2.69 mA)
JOINT_CURRENT_FULL_A = 648 * 2.69e-3
P0_HPA = 1013.25                        # ISA sea level
# HIL_SENSOR fields_updated bits: accel xyz + gyro xyz every step, mag and baro when sampled
_IMU_FIELDS = 0x003F
_MAG_FIELDS = 0x01C0
_BARO_FIELDS = 0x0200 | 0x0800 | 0x1000  # abs pressure, pressure alt, temperature


class HilError(RuntimeError):
    """A condition the user must fix (port, baud, firmware not answering, HIL refused)."""


class HilLinkLost(HilError):
    """The firmware stopped answering or the serial device went away during the run."""


@dataclass
class HilConfig:
    port: str                          # /dev/ttyACM0, a pty path, socket://host:port, ...
    baud: int = 921600
    rate_hz: float = 1000.0
    duration_s: float = 10.0
    seed: int = 0
    step_timeout_s: float = 0.25       # wait for one answer before the step counts as missed
    lost_after_s: float = 2.0          # no answer at all this long: the firmware is gone
    heartbeat_timeout_s: float = 5.0
    t0_us: int = 1_000_000             # time_usec of the first sensor frame
    battery_v: float = 16.0            # params battery_nominal: k_r unscaled
    mag_hz: float = 100.0
    baro_hz: float = 50.0
    camera_hz: float = 30.0            # the companion camera's pose frames (0: none)
    camera_pos_sigma: float = 0.003    # [m] per frame
    camera_att_sigma: float = 0.002    # [rad] per frame, per axis
    out: Path | None = None            # DIR for hil.tlog and hil_summary.json


@dataclass
class HilStats:
    steps: int = 0
    missed: int = 0
    late: int = 0                      # replies for an earlier time_usec (after a miss)
    bad_controls: int = 0              # NaN/Inf controls: held the last good ones
    rtt_s: list[float] = field(default_factory=list)
    rx_counts: dict[str, int] = field(default_factory=dict)
    rx_bytes: int = 0
    rx_bad: int = 0
    wall_s: float = 0.0
    stopped: str = "completed"


def open_port(url: str, baud: int):
    """pyserial port (``serial_for_url``: device paths, ``socket://``, ``loop://``), with
    the user-facing reasons when it cannot be opened."""
    import serial

    try:
        return serial.serial_for_url(url, baudrate=baud, timeout=0.01, write_timeout=1.0, exclusive=True)
    except serial.SerialException as exc:
        code = getattr(exc, "errno", None)
        text = str(exc)
        if code == errno.ENOENT or "No such file" in text:
            raise HilError(f"serial port {url} does not exist: is the Teensy plugged in (ls /dev/ttyACM*)?") from exc
        if code in (errno.EBUSY, errno.EAGAIN) or "lock" in text.lower() or "busy" in text.lower():
            raise HilError(f"serial port {url} is busy: another program (QGroundControl, MAVProxy, "
                           "aerohook gcs/log) holds it; close that first") from exc
        if code == errno.EACCES or "Permission" in text:
            raise HilError(f"no permission to open {url}: add yourself to the dialout group") from exc
        raise HilError(f"cannot open serial port {url}: {text}") from exc
    except ValueError as exc:
        raise HilError(f"bad port or baud rate ({url}, {baud}): {exc}") from exc


class HilBridge:
    """One HIL session: ``connect()`` (heartbeat, HIL_ENABLE = 1), then ``run()``."""

    def __init__(self, cfg: HilConfig, world: World | None = None, port: Any = None):
        if not (cfg.rate_hz > 0 and math.isfinite(cfg.rate_hz)) or 1e6 / cfg.rate_hz != int(1e6 / cfg.rate_hz):
            raise ValueError(f"rate_hz must divide 1 s into whole microseconds, got {cfg.rate_hz}")
        self.cfg = cfg
        self.D = mavlink_dialect.load()
        self.dt_us = int(1e6 / cfg.rate_hz)
        self.dt = self.dt_us * 1e-6
        self.world = world or World(config=PlantConfig(joint_input="current"), seed=cfg.seed)
        if world is None:
            self.world.place_on_ground()
        self.port = port if port is not None else open_port(cfg.port, cfg.baud)
        self.mav = self.D.MAVLink(None, srcSystem=255, srcComponent=self.D.MAV_COMP_ID_MISSIONPLANNER)
        self.mav.robust_parsing = True  # corrupt bytes come back as BAD_DATA, counted (wrong baud)
        self.target = 1
        self.stats = HilStats()
        self.tlog: TlogWriter | None = None
        if cfg.out is not None:
            Path(cfg.out).mkdir(parents=True, exist_ok=True)
            (Path(cfg.out) / "hil.tlog").unlink(missing_ok=True)  # TlogWriter appends
            self.tlog = TlogWriter(Path(cfg.out) / "hil.tlog")
        self.acks: list[Any] = []       # COMMAND_ACKs received, in order
        self.last_heartbeat: Any = None
        self.controls = np.zeros(16)
        self.throttle = np.zeros(4)
        self.joint_current = np.zeros(2)
        self.history: list[tuple[int, np.ndarray]] = []  # (time_usec, controls) of every answered step
        self.truth: Truth = self.world.truth()
        self._init_sensors(cfg.seed)

    # ---- sensors ---------------------------------------------------------------------
    def _init_sensors(self, seed: int) -> None:
        self._vehicle = _params.default().to_c()
        self._imu_m = ffi.new("ah_imu_model_t *")
        self._imu_s = ffi.new("ah_imu_state_t *")
        self._enc_m = ffi.new("ah_enc_model_t *")
        self._baro_m = ffi.new("ah_baro_model_t *")
        self._mag_m = ffi.new("ah_mag_model_t *")
        lib.ah_sens_default_imu(self._vehicle, self._imu_m)
        lib.ah_sens_default_enc(self._vehicle, self._enc_m)
        lib.ah_sens_default_baro(self._baro_m)
        lib.ah_sens_default_mag(self._mag_m)
        self._rng = ffi.new("ah_rng_t *")
        lib.ah_rng_seed(self._rng, int(seed) & 0xFFFFFFFFFFFFFFFF)
        self._drift = ffi.new("double *", 0.0)
        self._c3 = [ffi.new("double[3]") for _ in range(5)]
        self._c2 = [ffi.new("double[2]") for _ in range(4)]
        self._c4 = ffi.new("double[4]")
        self._mag_frd = np.zeros(3)
        self._baro = (P0_HPA, 0.0)
        self._mag_every = max(1, round(self.cfg.rate_hz / self.cfg.mag_hz))
        self._baro_every = max(1, round(self.cfg.rate_hz / self.cfg.baro_hz))
        self._k_m = float(_params.default().to_dict()["servo"]["k_m"])
        self._camera_every = max(1, round(self.cfg.rate_hz / self.cfg.camera_hz)) if self.cfg.camera_hz > 0 else 0

    def camera_frame(self) -> Any:
        """VISION_POSITION_ESTIMATE of the current truth: position with white noise, the
        attitude composed with a small random rotation (body side), as the Pi camera."""
        from .. import rotation

        tr = self.truth
        n = [lib.ah_rng_normal(self._rng) for _ in range(6)]
        p = [tr.xi[i] + self.cfg.camera_pos_sigma * n[i] for i in range(3)]
        dq = rotation.from_rotvec([self.cfg.camera_att_sigma * n[3 + i] for i in range(3)])
        q = rotation.mul(tr.xi[3:7], dq)
        ned = frames.enu_to_ned(p)
        rpy = rotation.to_euler(frames.quat_enu_flu_to_ned_frd(q))
        cov = [float("nan")] + [0.0] * 20  # covariance unknown
        return self.mav.vision_position_estimate_encode(0, *[float(v) for v in ned], *[float(v) for v in rpy], cov, 0)

    def sensor_frames(self, k: int, t_us: int) -> tuple[Any, Any]:
        """(AH_HIL_JOINT_SENSOR, HIL_SENSOR) for step k from the current truth."""
        tr = self.truth
        w, f, g, a = self._c3[0], self._c3[1], self._c3[2], self._c3[3]
        for i in range(3):
            w[i], f[i] = tr.omega_B[i], tr.specific_force_B[i]
        lib.ah_sens_imu(self._imu_m, self._imu_s, self._rng, w, f, self.dt, g, a)
        gyro = frames.flu_to_frd([g[0], g[1], g[2]])
        accel = frames.flu_to_frd([a[0], a[1], a[2]])
        bits = _IMU_FIELDS
        if k % self._mag_every == 0:
            for i in range(4):
                self._c4[i] = tr.xi[3 + i]
            lib.ah_sens_mag(self._mag_m, self._rng, self._c4, self._c3[4])
            self._mag_frd = frames.flu_to_frd([self._c3[4][i] for i in range(3)])
            bits |= _MAG_FIELDS
        if k % self._baro_every == 0:
            alt = lib.ah_sens_baro(self._baro_m, self._drift, self._rng, float(tr.xi[2]),
                                   self._baro_every * self.dt)
            self._baro = (P0_HPA * (1.0 - 2.25577e-5 * alt) ** 5.25588, alt)  # ISA troposphere
            bits |= _BARO_FIELDS
        th, thd, thm, thdm = self._c2
        for i in range(2):
            th[i], thd[i] = tr.xi[7 + i], tr.nu[6 + i]
        lib.ah_sens_encoders(self._enc_m, self._rng, th, thd, thm, thdm)
        effort = [float(self._k_m * c) for c in self.joint_current]  # eq 3.39: commanded torque
        joint = self.mav.ah_hil_joint_sensor_encode(t_us, [thm[0], thm[1]], [thdm[0], thdm[1]], effort)
        m = self._mag_frd
        sensor = self.mav.hil_sensor_encode(t_us, *accel, *gyro, m[0], m[1], m[2], self._baro[0], 0.0,
                                            self._baro[1], 25.0, bits, 0)
        return joint, sensor

    # ---- link ------------------------------------------------------------------------
    def _send(self, *msgs: Any) -> None:
        import serial

        buf = b"".join(m.pack(self.mav) for m in msgs)
        try:
            self.port.write(buf)
        except (serial.SerialException, OSError) as exc:
            raise HilLinkLost(f"the serial link failed while sending ({exc}): device unplugged or firmware gone") \
                from exc
        if self.tlog is not None:
            for m in msgs:
                self.tlog.write(m.get_msgbuf())

    def _receive(self) -> list[Any]:
        """Messages that arrived (waits up to the port timeout for the first byte)."""
        import serial

        try:
            data = self.port.read(1)
            if data:
                n = self.port.in_waiting
                if n:
                    data += self.port.read(n)
        except (serial.SerialException, OSError) as exc:
            raise HilLinkLost(f"the serial link failed ({exc}): device unplugged or the firmware process ended") \
                from exc
        if not data:
            return []
        self.stats.rx_bytes += len(data)
        out = []
        for m in self.mav.parse_buffer(data) or []:
            if m is None:
                continue
            name = m.get_type()
            if name == "BAD_DATA" or name.startswith("UNKNOWN_"):  # an unknown id cannot pass a CRC check
                self.stats.rx_bad += 1
                continue
            self.stats.rx_counts[name] = self.stats.rx_counts.get(name, 0) + 1
            if self.tlog is not None:
                self.tlog.write(m.get_msgbuf())
            if name == "HEARTBEAT" and m.get_srcSystem() != 255:
                self.last_heartbeat = m
            elif name == "COMMAND_ACK":
                self.acks.append(m)
            out.append(m)
        return out

    def wait_for(self, name: str, timeout_s: float, pred: Callable[[Any], bool] | None = None) -> Any:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            for m in self._receive():
                if m.get_type() == name and (pred is None or pred(m)):
                    return m
        return None

    def connect(self) -> None:
        """The vehicle's HEARTBEAT within heartbeat_timeout_s, then HIL_ENABLE = 1 confirmed."""
        end = time.monotonic() + self.cfg.heartbeat_timeout_s
        hb = None
        while hb is None and time.monotonic() < end:
            self._send(self.mav.heartbeat_encode(self.D.MAV_TYPE_GCS, self.D.MAV_AUTOPILOT_INVALID, 0, 0, 0))
            hb = self.wait_for("HEARTBEAT", 0.5, lambda m: m.get_srcSystem() != 255)
        if hb is None:
            s = self.stats
            if s.rx_bytes > 0 and not s.rx_counts:
                raise HilError(f"{s.rx_bytes} bytes from {self.cfg.port} in {self.cfg.heartbeat_timeout_s:g} s but "
                               f"no valid MAVLink frame: wrong baud rate (--baud, now {self.cfg.baud})?")
            raise HilError(f"no heartbeat from {self.cfg.port} in {self.cfg.heartbeat_timeout_s:g} s: is the firmware "
                           "running and is this its USB port?")
        self.target = hb.get_srcSystem()
        self.set_param_uint8("HIL_ENABLE", 1)

    def set_param_uint8(self, name: str, value: int) -> None:
        D = self.D
        packed = struct.unpack("<f", struct.pack("<I", value))[0]  # byte-wise integer encoding
        for _ in range(3):
            self._send(self.mav.param_set_encode(self.target, 1, name.encode(), packed, D.MAV_PARAM_TYPE_UINT8))
            pv = self.wait_for("PARAM_VALUE", 1.0, lambda m: m.param_id == name)
            if pv is None:
                continue
            got = struct.unpack("<I", struct.pack("<f", pv.param_value))[0] & 0xFF
            if got != value:
                raise HilError(f"the vehicle refused {name} = {value} (it reports {got}); see its STATUSTEXT")
            return
        raise HilError(f"no PARAM_VALUE for {name} after 3 tries: the firmware does not answer parameter sets")

    def command_long(self, command: int, *p: float) -> None:
        args = list(p) + [0.0] * (7 - len(p))
        self._send(self.mav.command_long_encode(self.target, 1, command, 0, *args))

    def arm(self, arm: bool = True) -> None:
        """COMPONENT_ARM_DISARM over the HIL link; the ACK lands in ``acks``."""
        self.command_long(self.D.MAV_CMD_COMPONENT_ARM_DISARM, 1.0 if arm else 0.0)

    # ---- lockstep --------------------------------------------------------------------
    def _apply(self, controls: np.ndarray) -> None:
        if not np.all(np.isfinite(controls)):
            self.stats.bad_controls += 1
            return
        self.controls = controls
        self.throttle = np.clip(controls[0:4], 0.0, 1.0) * 100.0
        self.joint_current = np.clip(controls[4:6], -1.0, 1.0) * JOINT_CURRENT_FULL_A

    def step(self, k: int) -> bool:
        """One lockstep step; True when answered in time."""
        t_us = self.cfg.t0_us + k * self.dt_us
        camera = (self.camera_frame(),) if self._camera_every and k % self._camera_every == 0 else ()
        self._send(*camera, *self.sensor_frames(k, t_us))
        t_sent = time.perf_counter()
        end = t_sent + self.cfg.step_timeout_s
        answered = False
        while not answered and time.perf_counter() < end:
            for m in self._receive():
                if m.get_type() != "HIL_ACTUATOR_CONTROLS":
                    continue
                if m.time_usec == t_us:
                    self.stats.rtt_s.append(time.perf_counter() - t_sent)
                    c = np.array(m.controls, dtype=np.float64)
                    self.history.append((t_us, c))
                    self._apply(c)
                    answered = True
                else:
                    self.stats.late += 1
        if not answered:
            self.stats.missed += 1
        self.truth = self.world.step(self.dt, self.throttle, self.joint_current, battery_v=self.cfg.battery_v)
        self.stats.steps += 1
        return answered

    def run(self, steps: int | None = None, on_step: Callable[["HilBridge", int], None] | None = None,
            progress: Callable[[int, int], None] | None = None) -> dict[str, Any]:
        """Lockstep for ``steps`` (default duration_s x rate_hz); returns the summary
        (also written to DIR/hil_summary.json). Raises HilLinkLost after writing it."""
        n = int(round(self.cfg.duration_s * self.cfg.rate_hz)) if steps is None else int(steps)
        t0 = time.perf_counter()
        last_answer = t0
        lost: HilLinkLost | None = None
        try:
            for k in range(n):
                if on_step is not None:
                    on_step(self, k)
                if self.step(k):
                    last_answer = time.perf_counter()
                elif time.perf_counter() - last_answer > self.cfg.lost_after_s:
                    raise HilLinkLost(f"no HIL_ACTUATOR_CONTROLS for {self.cfg.lost_after_s:g} s "
                                      f"(step {k}): the firmware stopped answering")
                if progress is not None:
                    progress(k + 1, n)
        except HilLinkLost as exc:
            lost = exc
            self.stats.stopped = f"link lost: {exc}"
        self.stats.wall_s = time.perf_counter() - t0
        summary = self.summary()
        if self.cfg.out is not None:
            (Path(self.cfg.out) / "hil_summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        if lost is not None:
            raise lost
        return summary

    def summary(self) -> dict[str, Any]:
        s = self.stats
        rtt = np.array(s.rtt_s) * 1e3
        tr = self.truth
        return {
            "port": self.cfg.port, "baud": self.cfg.baud, "rate_hz": self.cfg.rate_hz, "seed": self.cfg.seed,
            "steps": s.steps, "answered": len(s.rtt_s), "missed_steps": s.missed, "late_replies": s.late,
            "bad_controls": s.bad_controls, "sim_s": s.steps * self.dt, "wall_s": s.wall_s,
            "steps_per_s": s.steps / s.wall_s if s.wall_s > 0 else 0.0,
            "realtime_factor": s.steps * self.dt / s.wall_s if s.wall_s > 0 else 0.0,
            "rtt_ms": {"median": float(np.median(rtt)) if rtt.size else None,
                       "p99": float(np.percentile(rtt, 99)) if rtt.size else None,
                       "max": float(rtt.max()) if rtt.size else None},
            "rx_bytes": s.rx_bytes, "rx_bad_frames": s.rx_bad, "rx_messages": dict(sorted(s.rx_counts.items())),
            "stopped": s.stopped,
            "final": {"position_W": tr.xi[0:3].tolist(), "quaternion": tr.xi[3:7].tolist(),
                      "joints": tr.xi[7:9].tolist(), "rotor_w": tr.rotor_w.tolist(),
                      "throttle_pct": self.throttle.tolist(), "joint_current_a": self.joint_current.tolist()},
            "config": {k: (str(v) if isinstance(v, Path) else v) for k, v in asdict(self.cfg).items()},
        }

    def close(self) -> None:
        if self.tlog is not None:
            self.tlog.close()
        try:
            self.port.close()
        except Exception:  # closing a vanished device may fail; nothing left to lose
            pass
