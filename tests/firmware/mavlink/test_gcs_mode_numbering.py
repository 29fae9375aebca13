"""The flight-mode numbering each link carries (HEARTBEAT, CURRENT_MODE, AVAILABLE_MODES
custom_mode), checked at the message level (firmware host library) against
pymavlink's own decoders as the independent reference: interpret_px4_mode (what
MAVSDK and pymavlink read for PX4's layout) and mode_mapping_acm (what MAVProxy reads
for a quadrotor of any non-PX4 autopilot). PX4's layout until the client shows
ArduPilot's conventions, ArduCopter's numbers after; GCS_MODE_MAP pins either."""
from __future__ import annotations

import pytest
from pymavlink import mavutil

from helpers.mav_helpers import D, fw, Gcs  # noqa: F401 (fw: the fixture)

USB = 1
ACM = mavutil.mode_mapping_acm  # ArduCopter number -> name


class Bench:
    def __init__(self, fw):
        self.node = fw.FwMavlink((USB,))
        self.node.healthy_inputs()
        self.node.push_inputs()
        self.g = Gcs()
        self.t = 0

    def run(self, seconds: float, feed: bytes | None = None) -> list:
        if feed:
            self.node.feed(0, feed)
        out = []
        for _ in range(max(1, int(seconds * 1e6 / 2000))):
            self.t += 2000
            self.node.update(self.t)
            data = self.node.take_tx(0)
            if data:
                out += self.g.parse(data)
        return out

    def hb(self, seconds: float = 1.1, feed: bytes | None = None):
        hbs = [m for m in self.run(seconds, feed) if m.get_type() == "HEARTBEAT"]
        assert hbs, "no HEARTBEAT"
        return hbs[-1]

    def ack(self, msgs, cmd):
        acks = [m.result for m in msgs if m.get_type() == "COMMAND_ACK" and m.command == cmd]
        assert acks, f"no COMMAND_ACK for {cmd}"
        return acks[-1]

    def set_param(self, name: str, value: int) -> list:
        import struct
        wire = struct.unpack("<f", struct.pack("<I", value))[0]      # byte-wise, as declared
        got = self.run(0.1, self.g.frame("param_set", 1, 1, name.encode(), wire, D.MAV_PARAM_TYPE_UINT8))
        assert any(m.get_type() == "PARAM_VALUE" and m.param_id == name for m in got)
        return got

    def modes(self):
        got = self.run(0.3, self.g.command(D.MAV_CMD_REQUEST_MESSAGE, D.MAVLINK_MSG_ID_AVAILABLE_MODES, 0))
        return {m.mode_name: m for m in got if m.get_type() == "AVAILABLE_MODES"}


def px4_name(hb) -> str:
    return mavutil.interpret_px4_mode(hb.base_mode, hb.custom_mode)


def test_px4_layout_by_default_and_px4_mode_commands(fw):
    b = Bench(fw)
    hb = b.hb()
    assert hb.autopilot == D.MAV_AUTOPILOT_GENERIC and hb.base_mode & D.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert px4_name(hb) == "STABILIZED"                                       # MANUAL
    modes = b.modes()
    assert len(modes) == 6
    want = {"MANUAL": "STABILIZED", "HOLD": "LOITER", "OFFBOARD": "OFFBOARD", "MISSION": "MISSION",
            "RTL": "RTL", "LAND": "LAND"}
    for ours, px4 in want.items():   # QGroundControl names HEARTBEAT.custom_mode from these
        assert mavutil.interpret_px4_mode(0, modes[ours].custom_mode) == px4, ours
    # MAVSDK's DO_SET_MODE: (base, PX4 main, PX4 sub)
    flag = D.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    for main, sub, name in ((4, 3, "LOITER"), (6, 0, "OFFBOARD"), (4, 6, "LAND"), (7, 0, "STABILIZED")):
        msgs = b.run(0.1, b.g.command(D.MAV_CMD_DO_SET_MODE, flag, main, sub))
        assert b.ack(msgs, D.MAV_CMD_DO_SET_MODE) == D.MAV_RESULT_ACCEPTED, name
        hb = b.hb()
        assert px4_name(hb) == name
        cur = [m for m in b.run(0.3, b.g.command(D.MAV_CMD_REQUEST_MESSAGE, D.MAVLINK_MSG_ID_CURRENT_MODE))
               if m.get_type() == "CURRENT_MODE"][-1]
        assert cur.custom_mode == hb.custom_mode == cur.intended_custom_mode
    # QGroundControl's SET_MODE / DO_SET_MODE with the whole word AVAILABLE_MODES gave
    b.run(0.1, b.g.frame("set_mode", 1, flag, modes["HOLD"].custom_mode))
    assert px4_name(b.hb()) == "LOITER"
    msgs = b.run(0.1, b.g.command(D.MAV_CMD_DO_SET_MODE, flag, modes["LAND"].custom_mode))
    assert b.ack(msgs, D.MAV_CMD_DO_SET_MODE) == D.MAV_RESULT_ACCEPTED and px4_name(b.hb()) == "LAND"
    # PX4 modes this vehicle does not fly, and the mission (entered by MISSION_START only)
    for main, sub in ((2, 0), (4, 2), (4, 4), (8, 0)):
        msgs = b.run(0.1, b.g.command(D.MAV_CMD_DO_SET_MODE, flag, main, sub))
        assert b.ack(msgs, D.MAV_CMD_DO_SET_MODE) == D.MAV_RESULT_DENIED, (main, sub)
    assert px4_name(b.hb()) == "LAND"                                         # still PX4's layout


@pytest.mark.parametrize("trigger", ["request_data_stream", "ftp_param", "acm_number"])
def test_an_ardupilot_style_client_gets_arducopter_numbers_at_once(fw, trigger):
    b = Bench(fw)
    assert px4_name(b.hb()) == "STABILIZED"
    flag = D.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if trigger == "request_data_stream":          # MAVProxy's stream-rate request
        frame = b.g.frame("request_data_stream", 1, 1, 0, 4, 1)
    elif trigger == "ftp_param":                  # MAVProxy's parameter download over MAVFTP
        payload = bytearray(251)
        payload[3], name = 4, b"@PARAM/param.pck?withdefaults=1"
        payload[4], payload[12:12 + len(name)] = len(name), name
        frame = b.g.frame("file_transfer_protocol", 0, 1, 1, list(payload))
    else:                                         # pymavlink's set_mode_apm: DO_SET_MODE(1, LAND = 9)
        frame = b.g.command(D.MAV_CMD_DO_SET_MODE, flag, 9)
    msgs = b.run(0.05, frame)                     # the next HEARTBEAT comes at once, not in a second
    hbs = [m for m in msgs if m.get_type() == "HEARTBEAT"]
    assert hbs and hbs[-1].custom_mode in ACM
    assert ACM[hbs[-1].custom_mode] == ("LAND" if trigger == "acm_number" else "STABILIZE")
    assert mavutil.mode_string_v10(hbs[-1]) == ACM[hbs[-1].custom_mode]     # what MAVProxy shows
    mon = [m for m in msgs if m.get_type() == "AVAILABLE_MODES_MONITOR"]
    assert mon and mon[-1].seq == 1                                          # QGC re-reads the modes
    modes = b.modes()
    assert {name: ACM[m.custom_mode] for name, m in modes.items()} == {
        "MANUAL": "STABILIZE", "HOLD": "LOITER", "OFFBOARD": "GUIDED", "MISSION": "AUTO", "RTL": "RTL", "LAND": "LAND"}
    # MAVProxy's `mode LOITER` / `mode GUIDED` on this link: ArduCopter numbers
    for name in ("LOITER", "GUIDED", "RTL"):
        num = {v: k for k, v in ACM.items()}[name]
        msgs = b.run(0.1, b.g.command(D.MAV_CMD_DO_SET_MODE, flag, num))
        assert b.ack(msgs, D.MAV_CMD_DO_SET_MODE) == D.MAV_RESULT_ACCEPTED
        assert mavutil.mode_string_v10(b.hb()) == name


def test_other_mavftp_files_and_the_pinned_numberings(fw):
    b = Bench(fw)
    payload = bytearray(251)
    payload[3], name = 4, b"/fs/microsd/log.txt"
    payload[4], payload[12:12 + len(name)] = len(name), name
    assert px4_name(b.hb(feed=b.g.frame("file_transfer_protocol", 0, 1, 1, list(payload)))) == "STABILIZED"
    # GCS_MODE_MAP = 1: PX4's layout even for an ArduPilot-style client
    b.set_param("GCS_MODE_MAP", 1)
    assert px4_name(b.hb(feed=b.g.frame("request_data_stream", 1, 1, 0, 4, 1))) == "STABILIZED"
    # = 2: ArduCopter's numbers for everyone, at once (the next HEARTBEAT within 0.1 s)
    def first_hb(msgs):
        return next(m for m in msgs if m.get_type() == "HEARTBEAT")

    assert mavutil.mode_string_v10(first_hb(b.set_param("GCS_MODE_MAP", 2))) == "STABILIZE"
    b2 = Bench(fw)
    b2.run(1.1)
    assert mavutil.mode_string_v10(first_hb(b2.set_param("GCS_MODE_MAP", 2))) == "STABILIZE"
    # out of range: refused, nothing changes
    import struct
    wire = struct.unpack("<f", struct.pack("<I", 3))[0]
    got = b2.run(0.2, b2.g.frame("param_set", 1, 1, b"GCS_MODE_MAP", wire, D.MAV_PARAM_TYPE_UINT8))
    assert any(m.get_type() == "STATUSTEXT" for m in got)
    assert mavutil.mode_string_v10(b2.hb()) == "STABILIZE"
