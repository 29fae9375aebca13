"""Everything the ground station knows about the vehicle, updated message by message.

Pure bookkeeping on pymavlink messages (no I/O), so it is tested on synthetic
streams and shared by the dashboard, the logger and the tests. Values are kept in
aerohook's ENU/FLU frames (converted from MAVLink's NED/FRD here).
"""
from __future__ import annotations

from collections import defaultdict, deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import frames, rotation

__all__ = ["LinkStats", "Telemetry"]


@dataclass
class LinkStats:
    """Packet loss from MAVLink sequence numbers, per (system, component)."""

    received: int = 0
    lost: int = 0
    _last_seq: dict[tuple[int, int], int] = field(default_factory=dict)

    def update(self, sysid: int, compid: int, seq: int) -> None:
        key = (sysid, compid)
        last = self._last_seq.get(key)
        if last is not None:
            gap = (seq - last - 1) % 256
            if gap < 128:          # a large jump is a restart, not 128+ lost packets
                self.lost += gap
        self._last_seq[key] = seq
        self.received += 1

    @property
    def loss_ratio(self) -> float:
        total = self.received + self.lost
        return self.lost / total if total else 0.0


class Telemetry:
    """Latest vehicle state, per-message rates and link quality."""

    RATE_WINDOW_S = 2.0

    def __init__(self) -> None:
        self.link = LinkStats()
        self.last: dict[str, Any] = {}
        self._times: dict[str, deque[float]] = defaultdict(deque)
        self.last_heartbeat: float | None = None
        self.last_message: float | None = None
        self.attitude_rpy = np.full(3, np.nan)
        self.rates_B = np.full(3, np.nan)
        self.position_W = np.full(3, np.nan)
        self.velocity_W = np.full(3, np.nan)
        self.joints = np.full(2, np.nan)
        self.joint_rates = np.full(2, np.nan)
        self.joint_targets = np.full(2, np.nan)
        self.motors_us = np.full(4, np.nan)
        self.battery_v = float("nan")
        self.battery_remaining = -1
        self.armed = False
        self.mode = 0
        self.estimator: dict[str, Any] = {}
        self.statustext: deque[str] = deque(maxlen=5)

    # ------------------------------------------------------------------ updates
    def update(self, msg: Any, now: float) -> None:
        typ = msg.get_type()
        if typ == "BAD_DATA":
            return
        self.last[typ] = msg
        self.last_message = now
        q = self._times[typ]
        q.append(now)
        while q and now - q[0] > self.RATE_WINDOW_S:
            q.popleft()
        hdr = msg.get_header() if hasattr(msg, "get_header") else None
        if hdr is not None:
            self.link.update(hdr.srcSystem, hdr.srcComponent, hdr.seq)
        handler = getattr(self, f"_on_{typ.lower()}", None)
        if handler is not None:
            handler(msg, now)

    def _on_heartbeat(self, m: Any, now: float) -> None:
        self.last_heartbeat = now
        self.armed = bool(m.base_mode & 128)   # MAV_MODE_FLAG_SAFETY_ARMED
        from .modes import ah_mode

        mode = ah_mode(m.custom_mode)        # either numbering (aerohook.gcs.modes)
        self.mode = int(m.custom_mode) if mode is None else mode

    def _on_attitude_quaternion(self, m: Any, now: float) -> None:
        q = frames.quat_ned_frd_to_enu_flu(np.array([m.q1, m.q2, m.q3, m.q4]))
        self.attitude_rpy = rotation.to_euler(q)
        self.rates_B = np.array([m.rollspeed, -m.pitchspeed, -m.yawspeed])

    def _on_local_position_ned(self, m: Any, now: float) -> None:
        self.position_W = frames.ned_to_enu([m.x, m.y, m.z])
        self.velocity_W = frames.ned_to_enu([m.vx, m.vy, m.vz])

    def _on_ah_joint_state(self, m: Any, now: float) -> None:
        self.joints = np.asarray(m.position, dtype=float)
        self.joint_rates = np.asarray(m.velocity, dtype=float)
        self.joint_targets = np.asarray(m.target, dtype=float)

    def _on_servo_output_raw(self, m: Any, now: float) -> None:
        self.motors_us = np.array([m.servo1_raw, m.servo2_raw, m.servo3_raw, m.servo4_raw], dtype=float)

    def _on_sys_status(self, m: Any, now: float) -> None:
        self.battery_v = m.voltage_battery / 1000.0 if m.voltage_battery != 65535 else float("nan")
        self.battery_remaining = int(m.battery_remaining)

    def _on_ah_estimator_health(self, m: Any, now: float) -> None:
        self.estimator = {"pos_std": np.asarray(m.pos_std, float), "att_std": np.asarray(m.att_std, float),
                          "innovation_ratio": float(m.innovation_ratio), "flags": int(m.flags),
                          "failsafe": int(m.failsafe)}

    def _on_statustext(self, m: Any, now: float) -> None:
        text = m.text.decode(errors="replace") if isinstance(m.text, bytes) else str(m.text)
        self.statustext.append(text.rstrip("\x00"))

    # ------------------------------------------------------------------ queries
    def rates(self, now: float) -> dict[str, float]:
        """Messages per second over the last RATE_WINDOW_S, per type."""
        out = {}
        for typ, q in self._times.items():
            recent = [t for t in q if now - t <= self.RATE_WINDOW_S]
            if len(recent) >= 2:
                out[typ] = (len(recent) - 1) / max(recent[-1] - recent[0], 1e-9)
            elif recent:
                out[typ] = 1.0 / self.RATE_WINDOW_S
        return out

    def heartbeat_age(self, now: float) -> float:
        return float("inf") if self.last_heartbeat is None else now - self.last_heartbeat

    def connected(self, now: float, timeout_s: float = 5.0) -> bool:
        return self.heartbeat_age(now) < timeout_s
