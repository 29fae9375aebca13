"""Blocking ground-station services over one MAVLink connection: parameters
(PARAM_REQUEST_LIST / READ / SET / VALUE) and commands (COMMAND_LONG + COMMAND_ACK),
with timeouts and retries, for `aerohook param` and `aerohook cmd`."""
from __future__ import annotations

import math
import struct
import time
from typing import Any

__all__ = ["VehicleClient", "LinkTimeout", "encode_param", "decode_param"]


class LinkTimeout(RuntimeError):
    """The vehicle did not answer in time."""


def decode_param(msg: Any, d: Any) -> float | int:
    """PARAM_VALUE value: integers are packed byte-wise into the float (MAVLink param encoding)."""
    t = msg.param_type
    if t in (d.MAV_PARAM_TYPE_REAL32, d.MAV_PARAM_TYPE_REAL64):
        return float(msg.param_value)
    raw = struct.pack("<f", msg.param_value)
    fmt = {d.MAV_PARAM_TYPE_UINT8: "<B3x", d.MAV_PARAM_TYPE_INT8: "<b3x", d.MAV_PARAM_TYPE_UINT16: "<H2x",
           d.MAV_PARAM_TYPE_INT16: "<h2x", d.MAV_PARAM_TYPE_UINT32: "<I", d.MAV_PARAM_TYPE_INT32: "<i"}.get(t)
    return struct.unpack(fmt, raw)[0] if fmt else float(msg.param_value)


def encode_param(value: float | int, t: int, d: Any) -> float:
    if t in (d.MAV_PARAM_TYPE_REAL32, d.MAV_PARAM_TYPE_REAL64):
        return float(value)
    fmt = {d.MAV_PARAM_TYPE_UINT8: "<B3x", d.MAV_PARAM_TYPE_INT8: "<b3x", d.MAV_PARAM_TYPE_UINT16: "<H2x",
           d.MAV_PARAM_TYPE_INT16: "<h2x", d.MAV_PARAM_TYPE_UINT32: "<I", d.MAV_PARAM_TYPE_INT32: "<i"}[t]
    return struct.unpack("<f", struct.pack(fmt, int(value)))[0]


class VehicleClient:
    """Parameters and commands of the vehicle behind a pymavlink connection."""

    def __init__(self, conn: Any, target_system: int = 1, target_component: int = 1, timeout_s: float = 5.0):
        from ..mavlink.dialect import load

        self.d = load()
        self.conn = conn
        self.ts, self.tc = target_system, target_component
        self.timeout_s = timeout_s
        self.params: dict[str, tuple[float | int, int]] = {}   # name -> (value, MAV_PARAM_TYPE)
        self._last_hb = 0.0

    # ------------------------------------------------------------------ plumbing
    def _heartbeat(self) -> None:
        now = time.monotonic()
        if now - self._last_hb > 0.5:
            self.conn.mav.heartbeat_send(self.d.MAV_TYPE_GCS, self.d.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self._last_hb = now

    def _recv(self, types: list[str], until: float) -> Any:
        while time.monotonic() < until:
            self._heartbeat()
            msg = self.conn.recv_match(type=types, blocking=True, timeout=0.1)
            if msg is not None:
                if msg.get_type() == "PARAM_VALUE":
                    self._store(msg)
                return msg
        return None

    def _store(self, msg: Any) -> None:
        name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode(errors="replace")
        self.params[name.rstrip("\x00")] = (decode_param(msg, self.d), int(msg.param_type))

    def wait_heartbeat(self) -> Any:
        end = time.monotonic() + self.timeout_s
        while time.monotonic() < end:
            m = self._recv(["HEARTBEAT"], end)
            if m is not None and m.get_srcSystem() == self.ts:
                return m
        raise LinkTimeout(f"no HEARTBEAT from system {self.ts} in {self.timeout_s:g} s: is the vehicle on, the "
                          "link right (port, baud rate) and nothing else holding the port?")

    # ------------------------------------------------------------------ parameters
    def fetch_all(self, retries: int = 3) -> dict[str, tuple[float | int, int]]:
        """The whole list; missing indices are re-requested one by one."""
        self.conn.mav.param_request_list_send(self.ts, self.tc)
        count, seen = None, set()
        end = time.monotonic() + self.timeout_s
        while time.monotonic() < end:
            m = self._recv(["PARAM_VALUE"], end)
            if m is None:
                break
            count = m.param_count
            seen.add(m.param_index)
            end = time.monotonic() + 1.0        # the list is still arriving
            if count is not None and len(seen) >= count:
                return dict(self.params)
        if count is None:
            raise LinkTimeout("no PARAM_VALUE in reply to PARAM_REQUEST_LIST")
        for _ in range(retries):
            missing = [i for i in range(count) if i not in seen]
            if not missing:
                break
            for i in missing:
                self.conn.mav.param_request_read_send(self.ts, self.tc, b"", i)
                m = self._recv(["PARAM_VALUE"], time.monotonic() + 1.0)
                if m is not None:
                    seen.add(m.param_index)
        if len(seen) < count:
            raise LinkTimeout(f"received {len(seen)} of {count} parameters")
        return dict(self.params)

    def get(self, name: str) -> float | int:
        for _ in range(3):
            self.conn.mav.param_request_read_send(self.ts, self.tc, name.encode(), -1)
            end = time.monotonic() + 1.5
            while time.monotonic() < end:
                m = self._recv(["PARAM_VALUE"], end)
                if m is not None and name in self.params and self._name(m) == name:
                    return self.params[name][0]
        raise LinkTimeout(f"parameter {name!r} was not answered (unknown name?)")

    @staticmethod
    def _name(m: Any) -> str:
        n = m.param_id if isinstance(m.param_id, str) else m.param_id.decode(errors="replace")
        return n.rstrip("\x00")

    def set(self, name: str, value: float | int) -> float | int:
        """Sets a parameter; returns the value the vehicle now holds. Raises ValueError
        when the vehicle refuses (it echoes the unchanged value)."""
        if name not in self.params:
            self.get(name)
        t = self.params[name][1]
        if not math.isfinite(float(value)):
            raise ValueError(f"{name}: value must be finite")
        for _ in range(3):
            self.conn.mav.param_set_send(self.ts, self.tc, name.encode(), encode_param(value, t, self.d), t)
            end = time.monotonic() + 1.5
            while time.monotonic() < end:
                m = self._recv(["PARAM_VALUE"], end)
                if m is not None and self._name(m) == name:
                    got = self.params[name][0]
                    if (abs(float(got) - float(value)) <= 1e-6 * max(1.0, abs(float(value)))):
                        return got
                    raise ValueError(f"the vehicle refused {name} = {value} (it keeps {got}); see its STATUSTEXT")
        raise LinkTimeout(f"no PARAM_VALUE for {name} after 3 PARAM_SET")

    # ------------------------------------------------------------------ commands
    def command(self, cmd: int, *params: float) -> int:
        """COMMAND_LONG with retries (confirmation field counts up); returns the MAV_RESULT."""
        p = list(params) + [0.0] * (7 - len(params))
        for confirmation in range(3):
            self.conn.mav.command_long_send(self.ts, self.tc, cmd, confirmation, *p)
            end = time.monotonic() + 1.5
            while time.monotonic() < end:
                m = self._recv(["COMMAND_ACK"], end)
                if m is not None and m.command == cmd:
                    return int(m.result)
        raise LinkTimeout(f"no COMMAND_ACK for command {cmd}")

    def arm(self, arm: bool = True, force: bool = False) -> int:
        return self.command(self.d.MAV_CMD_COMPONENT_ARM_DISARM, 1.0 if arm else 0.0, 21196.0 if force else 0.0)


def _mode_number(d, mode: str | int) -> int:
    """AH_MODE by name (manual, hold, land, offboard) or number."""
    if isinstance(mode, int) or str(mode).isdigit():
        return int(mode)
    name = f"AH_MODE_{str(mode).upper()}"
    if not hasattr(d, name):
        raise ValueError(f"unknown mode {mode!r}: use manual, hold, land or offboard")
    return int(getattr(d, name))


def set_mode(client: VehicleClient, mode: str | int) -> int:
    """MAV_CMD_DO_SET_MODE with the aerohook custom mode; returns the MAV_RESULT."""
    d = client.d
    return client.command(d.MAV_CMD_DO_SET_MODE, float(d.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED),
                          float(_mode_number(d, mode)))


def set_joint_targets(client: VehicleClient, theta1: float, theta2: float) -> int:
    """The dialect's joint-target command (angles in rad); refused outside the joint limits."""
    return client.command(client.d.MAV_CMD_AH_SET_JOINT_TARGET, float(theta1), float(theta2))


def send_position_setpoint(client: VehicleClient, p_enu, yaw_enu: float = 0.0) -> None:
    """SET_POSITION_TARGET_LOCAL_NED for a position + yaw given in ENU (converted here)."""
    import numpy as np

    from .. import frames

    d = client.d
    p_ned = frames.enu_to_ned(np.asarray(p_enu, dtype=float))
    yaw_ned = float(np.pi / 2 - yaw_enu)        # heading from north, clockwise
    ignore = (d.POSITION_TARGET_TYPEMASK_VX_IGNORE | d.POSITION_TARGET_TYPEMASK_VY_IGNORE
              | d.POSITION_TARGET_TYPEMASK_VZ_IGNORE | d.POSITION_TARGET_TYPEMASK_AX_IGNORE
              | d.POSITION_TARGET_TYPEMASK_AY_IGNORE | d.POSITION_TARGET_TYPEMASK_AZ_IGNORE
              | d.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)
    client.conn.mav.set_position_target_local_ned_send(0, client.ts, client.tc, d.MAV_FRAME_LOCAL_NED, ignore,
                                                       *p_ned, 0, 0, 0, 0, 0, 0, yaw_ned, 0)
