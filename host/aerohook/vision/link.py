"""The companion's MAVLink link to the flight controller (pymavlink, project dialect, over pyserial).

Sends VISION_POSITION_ESTIMATE (body pose, NED / FRD at the boundary, covariance, reset
counter), LANDING_TARGET (the pallet: MAV_FRAME_LOCAL_NED, quaternion, position_valid),
HEARTBEAT (MAV_TYPE_ONBOARD_CONTROLLER) and STATUSTEXT; keeps the two clocks together with
TIMESYNC (MAVLink's time synchronisation: a request carries tc1 = 0 and our ts1, the
vehicle answers with its own time in tc1 and echoes ts1; offset = tc1 - (ts1 + t_rx) / 2,
the exchange with the shortest round trip of the recent ones wins). Reads the vehicle's
ATTITUDE_QUATERNION (asked for with MAV_CMD_SET_MESSAGE_INTERVAL) as the attitude prior.
"""
from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field

from .dictionaries import VisionError

MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY = 197
MSG_ATTITUDE_QUATERNION = 31


def parse_link(spec: str) -> tuple[str, int]:
    """'serial:/dev/serial0:921600' -> ('/dev/serial0', 921600); any pyserial URL in the middle."""
    kind, _, rest = spec.partition(":")
    url, _, baud = rest.rpartition(":")
    if kind != "serial" or not url or not baud.isdigit() or int(baud) <= 0:
        raise VisionError(f"--link expects serial:PORT:BAUD (e.g. serial:/dev/serial0:921600), got {spec!r}")
    return url, int(baud)


@dataclass
class LinkCounters:
    vision_sent: int = 0
    landing_target_sent: int = 0
    timesync_sent: int = 0
    timesync_replies: int = 0
    statustext_sent: int = 0
    rx_messages: int = 0
    attitude_rx: int = 0
    estimator_health: dict = field(default_factory=dict)


class CompanionLink:
    def __init__(self, port, clock=time.monotonic_ns) -> None:
        from ..mavlink import dialect as mavlink_dialect

        self.port = port
        self.clock = clock
        self.mod = mavlink_dialect.load()
        self.mav = self.mod.MAVLink(self, srcSystem=1, srcComponent=MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY)
        self.rx = self.mod.MAVLink(None)
        self.rx.robust_parsing = True
        self.c = LinkCounters()
        self._ts: deque = deque(maxlen=8)       # (round trip ns, offset ns)
        self.offset_ns: int | None = None       # vehicle clock - ours
        self.attitude_q = None                  # last ATTITUDE_QUATERNION as q_WB (ENU / FLU) [w, x, y, z]
        self.attitude_t = 0.0
        self.camera_fused = False

    @classmethod
    def open(cls, spec: str) -> "CompanionLink":
        import serial

        url, baud = parse_link(spec)
        try:
            port = serial.serial_for_url(url, baudrate=baud, timeout=0, write_timeout=1.0)
        except (serial.SerialException, ValueError, OSError) as e:
            raise VisionError(f"cannot open {url}: {e}") from None
        return cls(port)

    # pymavlink writes through this
    def write(self, data: bytes) -> None:
        import serial

        try:
            self.port.write(data)
        except (serial.SerialException, OSError) as e:
            raise VisionError(f"link write failed: {e}") from None

    def close(self) -> None:
        self.port.close()

    # ---- clocks
    def vehicle_time_us(self, t_mono_s: float) -> int:
        """A host monotonic time [s] on the vehicle's clock [us] (our own clock until TIMESYNC answers)."""
        ns = int(t_mono_s * 1e9) + (self.offset_ns or 0)
        return max(ns // 1000, 0)

    def request_timesync(self) -> None:
        self.mav.send(self.mod.MAVLink_timesync_message(0, self.clock()))
        self.c.timesync_sent += 1

    def _on_timesync(self, m) -> None:
        if m.tc1 == 0:  # a request from the other side: answer it (the vehicle may sync to us too)
            self.mav.send(self.mod.MAVLink_timesync_message(self.clock(), m.ts1))
            return
        now = self.clock()
        rtt = now - m.ts1
        if rtt < 0 or rtt > 10_000_000_000:
            return  # not one of ours
        self.c.timesync_replies += 1
        self._ts.append((rtt, m.tc1 - (m.ts1 + now) // 2))
        self.offset_ns = min(self._ts)[1]

    # ---- receive
    def poll(self) -> None:
        import serial

        try:
            data = self.port.read(4096)
        except (serial.SerialException, OSError) as e:
            raise VisionError(f"link read failed: {e}") from None
        if not data:
            return
        for m in self.rx.parse_buffer(data) or []:
            self.c.rx_messages += 1
            t = m.get_type()
            if t == "TIMESYNC":
                self._on_timesync(m)
            elif t == "ATTITUDE_QUATERNION":
                import numpy as np

                from .. import frames

                self.attitude_q = frames.quat_ned_frd_to_enu_flu(np.array([m.q1, m.q2, m.q3, m.q4]))
                self.attitude_t = time.monotonic()
                self.c.attitude_rx += 1
            elif t == "AH_ESTIMATOR_HEALTH":
                self.camera_fused = bool(m.flags & 4) if hasattr(m, "flags") else False
                self.c.estimator_health = {"flags": int(m.flags), "innovation_ratio": float(m.innovation_ratio)}

    # ---- send
    def heartbeat(self) -> None:
        self.mav.send(self.mod.MAVLink_heartbeat_message(18, 8, 0, 0, 4, 3))  # ONBOARD_CONTROLLER, INVALID, ACTIVE

    def request_interval(self, msg_id: int, hz: float) -> None:
        """MAV_CMD_SET_MESSAGE_INTERVAL (511) for a stream of the vehicle on this link."""
        self.mav.send(self.mod.MAVLink_command_long_message(1, 1, 511, 0, float(msg_id), 1e6 / hz, 0, 0, 0, 0, 0))

    def statustext(self, text: str, severity: int = 4) -> None:
        self.mav.send(self.mod.MAVLink_statustext_message(severity, text[:50].encode(), 0, 0))
        self.c.statustext_sent += 1

    def send_vision(self, t_us: int, p_ned, rpy, cov21: list[float], reset_counter: int) -> None:
        m = self.mod.MAVLink_vision_position_estimate_message(int(t_us), *(float(v) for v in p_ned),
                                                             *(float(v) for v in rpy), cov21, reset_counter & 0xFF)
        self.mav.send(m)
        self.c.vision_sent += 1

    def send_landing_target(self, t_us: int, p_ned, q_ned, distance: float, target_num: int = 0) -> None:
        """The pallet in MAV_FRAME_LOCAL_NED (1), LANDING_TARGET_TYPE_VISION_FIDUCIAL (2: the pallet's ArUco markers), position_valid 1."""
        m = self.mod.MAVLink_landing_target_message(int(t_us), target_num, 1, 0.0, 0.0, float(distance), 0.0, 0.0,
                                                    *(float(v) for v in p_ned), [float(v) for v in q_ned],
                                                    self.mod.LANDING_TARGET_TYPE_VISION_FIDUCIAL, 1)
        self.mav.send(m)
        self.c.landing_target_sent += 1
