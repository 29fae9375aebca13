"""Several ground stations at once on the flying SITL: `aerohook sim --gcs udpin:P
--gcs tcpin:Q` serves two pymavlink stations on one UDP port and one over TCP, each
sees the vehicle's heartbeat and gets its own command answered; the endpoints bind
to loopback; a malformed endpoint is a one-line error, exit 2."""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

from aerohook.mavlink import dialect as mavlink_dialect
from aerohook.gcs.router import LOOPBACK, parse_endpoint
from sitl_link import free_port

AEROHOOK = str(Path(sys.executable).parent / "aerohook")


def free_tcp_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_endpoints_parse_and_default_to_loopback():
    assert parse_endpoint("udpin:14550").host == LOOPBACK
    assert parse_endpoint("tcpin:5760").host == LOOPBACK
    assert parse_endpoint("udpin:0.0.0.0:14550").host == "0.0.0.0"
    assert parse_endpoint("udpout:10.0.0.2:14550").port == 14550
    for bad in ("udpout:14550", "serial:/dev/ttyACM0", "udpin:host:notaport", "tcpin:70000"):
        with pytest.raises(ValueError):
            parse_endpoint(bad)
    out = subprocess.run([AEROHOOK, "sim", "--gcs", "udp:1:2", "--duration", "1"], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 2 and "--gcs" in out.stderr and len(out.stderr.strip().splitlines()) == 1


def test_three_stations_at_once(make_target, tmp_path):
    make_target("fwlib")
    udp, tcp = free_port(), free_tcp_port()
    sim = subprocess.Popen([AEROHOOK, "sim", "--gcs", f"udpin:{udp}", "--gcs", f"tcpin:{tcp}", "--realtime",
                            "--duration", "40", "--no-progress", "--out", str(tmp_path)],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        D = mavlink_dialect.load()
        stations = []
        end = time.time() + 30
        while len(stations) < 3 and time.time() < end:   # the simulator takes a while to start
            try:
                if len(stations) < 2:
                    stations.append(mavlink_dialect.connect(f"udpout:127.0.0.1:{udp}", source_system=250 + len(stations)))
                else:
                    stations.append(mavlink_dialect.connect(f"tcp:127.0.0.1:{tcp}", source_system=252))
            except OSError:
                time.sleep(0.5)
        assert len(stations) == 3
        for s in stations:  # announce each; every one must hear the vehicle
            s.mav.heartbeat_send(6, 8, 0, 0, 0)
        for k, s in enumerate(stations):
            hb, t_end = None, time.time() + 20
            while hb is None and time.time() < t_end:
                s.mav.heartbeat_send(6, 8, 0, 0, 0)
                hb = s.recv_match(type="HEARTBEAT", blocking=True, timeout=1.0)
                if hb is not None and hb.get_srcSystem() != 1:
                    hb = None
            assert hb is not None, f"station {k} hears no vehicle"
        for k, s in enumerate(stations):  # each one's own command, answered to it
            ack, t_end, tries = None, time.time() + 10, 0
            while ack is None and time.time() < t_end:
                # the command protocol: a sender retries until the ACK comes (a busy machine loses some)
                s.mav.command_long_send(1, 1, D.MAV_CMD_REQUEST_MESSAGE, tries, D.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                                        0, 0, 0, 0, 0, 0)
                tries += 1
                a = s.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0)
                if a is not None and a.command == D.MAV_CMD_REQUEST_MESSAGE and a.target_system == 250 + k:
                    ack = a
            assert ack is not None and ack.result == D.MAV_RESULT_ACCEPTED, k
    finally:
        sim.kill()
        sim.wait(timeout=10)
