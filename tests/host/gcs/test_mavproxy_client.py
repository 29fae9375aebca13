"""The real MAVProxy, scripted through its console, against the firmware's MAVLink
node in the stand-in SITL: mode names, integer parameters read and set, `wp load` of
a QGC WPL pick-and-place and `wp list`, `mode LAND`, `arm throttle`; afterwards a
pymavlink station checks on the vehicle what MAVProxy did. MAVProxy runs in
real time (about 25 s); every wait is bounded."""
from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from helpers.mav_helpers import tunables
from sitl_link import Station, sitl

MAVPROXY = Path(sys.executable).parent / "mavproxy.py"
WPL = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t47.3977418\t8.5455939\t488.0\t1
1\t0\t3\t22\t0\t0\t0\t0\t47.3977418\t8.5455939\t1.0\t1
2\t0\t3\t16\t0\t0\t0\t90\t47.3977598\t8.5455939\t1.0\t1
3\t0\t2\t211\t1\t1\t0\t0\t0\t0\t0\t1
4\t0\t3\t16\t0\t0\t0\t90\t47.3977418\t8.5456139\t1.2\t1
5\t0\t2\t211\t1\t0\t0\t0\t0\t0\t0\t1
6\t0\t3\t21\t0\t0\t0\t0\t47.3977418\t8.5455939\t0.0\t1
"""


class Console:
    def __init__(self, port: int, state: Path):
        self.p = subprocess.Popen([sys.executable, str(MAVPROXY), f"--master=udpout:127.0.0.1:{port}", "--nowait",
                                   "--default-modules=param,wp,mode,arm,cmdlong", f"--state-basedir={state}"],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                  bufsize=1, cwd=state)
        self.lines: list[str] = []
        threading.Thread(target=lambda: [self.lines.append(x) for x in self.p.stdout], daemon=True).start()

    def text(self) -> str:
        return "".join(self.lines)

    def until(self, what: str, timeout: float) -> bool:
        end = time.time() + timeout
        while time.time() < end:
            if what in self.text():
                return True
            time.sleep(0.1)
        return False

    def send(self, cmd: str, expect: str, timeout: float = 8.0) -> None:
        self.p.stdin.write(cmd + "\n")
        self.p.stdin.flush()
        assert self.until(expect, timeout), f"{cmd!r}: no {expect!r} in\n{self.text()[-2000:]}"

    def close(self) -> None:
        self.p.kill()
        self.p.wait(timeout=10)


@pytest.mark.skipif(not MAVPROXY.exists(), reason="MAVProxy not installed")
def test_mavproxy_scripted(make_target, tmp_path):
    make_target("sitl")
    (tmp_path / "plan.txt").write_text(WPL)
    with sitl(duration=58) as port:
        # the site's origin first (a global plan needs it); one peer per port: this
        # station leaves before MAVProxy connects
        gs = Station(port)
        gs.m.mav.set_gps_global_origin_send(1, 473977418, 85455939, 488000)
        assert gs.wait("GPS_GLOBAL_ORIGIN", 3.0) is not None
        gs.close()
        time.sleep(1.2)
        con = Console(port, tmp_path)
        try:
            assert con.until(f"Received {len(tunables())} parameters", 20), con.text()[-2000:]
            assert "STABILIZE>" in con.text()        # AH_MODE_MANUAL by its ArduCopter-numbered name
            # MAVProxy reads and writes values C-cast: its first integer set tells the
            # vehicle, which then re-sends every value that way on this link
            con.send("param set UAM_FF 2", "")
            time.sleep(1.5)
            con.send("param show UAM_FF", "2.0")
            time.sleep(1.0)
            con.send("param show RADIO_BAUD", "9600.0")
            con.send("param set COMP_BAUD 460800", "")
            time.sleep(1.5)
            con.send("param show COMP_BAUD", "460800.0")
            assert "Failed to set UAM_FF" not in con.text()
            con.send(f"wp load {tmp_path / 'plan.txt'}", "MISSION_ACK: TYPE_MISSION: ACCEPTED")
            con.send("wp list", "Saved 7 waypoints")
            listed = [x.split()[0] for x in con.lines if x[:3].strip().isdigit() and " p1=" in x]
            assert listed[-7:] == ["16", "22", "16", "211", "16", "211", "21"]
            con.send("mode LAND", "DO_SET_MODE: ACCEPTED")
            assert con.until("LAND>", 5)
            con.send("arm throttle", "COMPONENT_ARM_DISARM: ACCEPTED")
        finally:
            con.close()
        # what MAVProxy did, seen on the vehicle by an independent station
        gs = Station(port)
        try:
            D = gs.D
            hb = gs.wait("HEARTBEAT", 3.0)
            assert hb.custom_mode == D.AH_MODE_LAND and hb.base_mode & D.MAV_MODE_FLAG_SAFETY_ARMED
            # this link now declares C-cast values (AUTOPILOT_VERSION), as it sends them
            assert gs.command(D.MAV_CMD_REQUEST_MESSAGE, D.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == D.MAV_RESULT_ACCEPTED
            caps = gs.wait("AUTOPILOT_VERSION", 3.0).capabilities
            assert caps & D.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
            assert not caps & D.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
            for name, want in (("UAM_FF", 2), ("COMP_BAUD", 460800)):
                gs.m.mav.param_request_read_send(1, 1, name.encode(), -1)
                v = gs.wait("PARAM_VALUE", 3.0, lambda m, n=name: m.param_id == n)
                assert v.param_type == D.MAV_PARAM_TYPE_INT32 and v.param_value == float(want)
            gs.m.mav.mission_request_list_send(1, 1, 0)
            assert gs.wait("MISSION_COUNT", 3.0).count == 7
            gs.command(D.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196)
        finally:
            gs.close()
