"""Series for the flight report from a tlog: attitude, position (and position targets
when logged), joints and their targets, motor outputs, estimator health, link quality
and the events (STATUSTEXT, failsafe changes, mode changes, arming), on one time axis
in seconds from the first record."""
from __future__ import annotations

import math
from pathlib import Path

from ...mavlink.tlog import read_messages
from ..modes import mode_name

TYPES = ["ATTITUDE_QUATERNION", "ATTITUDE", "LOCAL_POSITION_NED", "POSITION_TARGET_LOCAL_NED", "AH_JOINT_STATE",
         "SERVO_OUTPUT_RAW", "AH_ESTIMATOR_HEALTH", "SYS_STATUS", "STATUSTEXT", "HEARTBEAT", "AH_LINK_STATS"]


def _euler_deg(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """(roll, pitch, yaw) [deg] of a NED/FRD quaternion (ATTITUDE_QUATERNION q1..q4)."""
    from ... import rotation

    roll, pitch, yaw = rotation.to_euler([w, x, y, z])
    return math.degrees(roll), math.degrees(pitch), math.degrees(yaw)


def _panel(title: str, unit: str, names: list[str]) -> dict:
    return {"title": title, "unit": unit, "series": [{"name": n, "t": [], "v": []} for n in names]}


def extract(path: str | Path) -> dict:
    """The report's data; ValueError when the file holds no MAVLink messages."""
    att = _panel("Attitude", "deg", ["roll", "pitch", "yaw"])
    pos = _panel("Position (NED) and targets", "m", ["x", "y", "z", "x target", "y target", "z target"])
    jnt = _panel("Joints", "deg", ["joint 1", "joint 2", "joint 1 target", "joint 2 target"])
    mot = _panel("Motors", "us", ["motor 1", "motor 2", "motor 3", "motor 4"])
    est = _panel("Estimator", "", ["innovation test ratio", "pos std x [m]", "pos std y [m]", "pos std z [m]"])
    link = _panel("Link quality", "%", ["drop rate (vehicle rx)", "heartbeat gap [s]"])
    events: list[dict] = []
    t0 = None
    last_fs, last_mode, last_armed, last_hb = None, None, None, None
    n = 0

    def add(panel: dict, k: int, t: float, v: float) -> None:
        if v is not None and math.isfinite(v):
            s = panel["series"][k]
            s["t"].append(round(t, 4))
            s["v"].append(round(v, 5))

    for m in read_messages(path, types=TYPES):
        n += 1
        ts = float(getattr(m, "_timestamp", 0.0))
        t0 = ts if t0 is None else t0
        t = ts - t0
        kind = m.get_type()
        if kind == "ATTITUDE_QUATERNION":
            for k, v in enumerate(_euler_deg(m.q1, m.q2, m.q3, m.q4)):
                add(att, k, t, v)
        elif kind == "LOCAL_POSITION_NED":
            for k, v in enumerate((m.x, m.y, m.z)):
                add(pos, k, t, v)
        elif kind == "POSITION_TARGET_LOCAL_NED":
            for k, v in enumerate((m.x, m.y, m.z)):
                add(pos, 3 + k, t, v)
        elif kind == "AH_JOINT_STATE":
            for k in range(2):
                add(jnt, k, t, math.degrees(m.position[k]))
                add(jnt, 2 + k, t, math.degrees(m.target[k]))
        elif kind == "SERVO_OUTPUT_RAW":
            for k, v in enumerate((m.servo1_raw, m.servo2_raw, m.servo3_raw, m.servo4_raw)):
                add(mot, k, t, float(v))
        elif kind == "AH_ESTIMATOR_HEALTH":
            add(est, 0, t, m.innovation_ratio)
            for k in range(3):
                add(est, 1 + k, t, m.pos_std[k])
            if m.failsafe != last_fs:
                if last_fs is not None:
                    events.append({"t": round(t, 3), "kind": "failsafe", "text": f"failsafe bits {last_fs} -> {m.failsafe}"})
                last_fs = m.failsafe
        elif kind == "SYS_STATUS":
            add(link, 0, t, m.drop_rate_comm / 100.0)
        elif kind == "STATUSTEXT":
            events.append({"t": round(t, 3), "kind": "text", "text": str(m.text)})
        elif kind == "HEARTBEAT" and m.get_srcSystem() != 255 and m.type != 6:
            if last_hb is not None:
                add(link, 1, t, t - last_hb)
            last_hb = t
            armed = bool(m.base_mode & 128)
            if last_mode is not None and m.custom_mode != last_mode:
                events.append({"t": round(t, 3), "kind": "mode",
                               "text": f"mode {mode_name(last_mode)} -> {mode_name(m.custom_mode)}"})
            if last_armed is not None and armed != last_armed:
                events.append({"t": round(t, 3), "kind": "arming", "text": "armed" if armed else "disarmed"})
            last_mode, last_armed = m.custom_mode, armed
    if n == 0:
        raise ValueError(f"{path}: no MAVLink messages (not a tlog?)")
    panels = [p for p in (att, pos, jnt, mot, est, link) if any(s["t"] for s in p["series"])]
    for p in panels:
        p["series"] = [s for s in p["series"] if s["t"]]
    duration = max((s["t"][-1] for p in panels for s in p["series"]), default=0.0)
    return {"source": Path(path).name, "messages": n, "duration_s": duration, "panels": panels, "events": events}
