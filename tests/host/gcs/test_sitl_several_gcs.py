"""The SITL binary serves several ground stations on one UDP port at once (each
hears the vehicle and gets its own answers) and listens on loopback only unless told
otherwise (--bind)."""
from __future__ import annotations

import time

from sitl_link import Station, sitl


def bound_address(port: int) -> str | None:
    """The local address a UDP socket on this port is bound to (/proc/net/udp)."""
    for line in open("/proc/net/udp").read().splitlines()[1:]:
        local = line.split()[1]
        addr, p = local.split(":")
        if int(p, 16) == port:
            return ".".join(str(int(addr[k:k + 2], 16)) for k in (6, 4, 2, 0))
    return None


def test_two_stations_one_port_loopback(make_target):
    make_target("sitl")
    with sitl(duration=30) as port:
        a = Station(port)
        b = Station(port)
        try:
            assert bound_address(port) == "127.0.0.1"
            D = a.D
            # both keep hearing the vehicle
            for s in (a, b):
                assert s.wait("HEARTBEAT", 3.0, lambda m: m.get_srcSystem() == 1) is not None
            # a's command is answered to a (ACK target), and b hears it too but sees it is not its own
            a.m.mav.command_long_send(1, 1, D.MAV_CMD_REQUEST_MESSAGE, 0, D.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
            ack_a = a.wait("COMMAND_ACK", 3.0, lambda m: m.command == D.MAV_CMD_REQUEST_MESSAGE)
            assert ack_a is not None and ack_a.target_system == 255 and ack_a.target_component == 190
            assert b.wait("AUTOPILOT_VERSION", 3.0) is not None  # telemetry and answers reach every station
            b.m.mav.param_request_read_send(1, 1, b"TEL_HB_HZ", -1)
            assert b.wait("PARAM_VALUE", 3.0, lambda m: m.param_id == "TEL_HB_HZ") is not None
        finally:
            a.close()
            b.close()
    with sitl(duration=5, extra=("--bind", "0.0.0.0")) as port:
        time.sleep(0.5)
        assert bound_address(port) == "0.0.0.0"
