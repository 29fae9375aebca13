"""The SITL process's UDP links: they listen on loopback unless `--listen ADDR`
opens them, and the radio endpoint sends its telemetry to every ground station that
talked to it (as the radio's broadcast reaches all in range), not only the last one."""
from __future__ import annotations

import socket
import subprocess
import time
from pathlib import Path

import pytest

from helpers.net import free_port
from helpers.mav_helpers import Gcs


def bound_address(port: int, timeout: float = 10.0) -> str | None:
    """The local address a UDP socket on ``port`` is bound to, from /proc/net/udp."""
    end = time.time() + timeout
    while time.time() < end:
        for line in Path("/proc/net/udp").read_text().splitlines()[1:]:
            local = line.split()[1]
            addr_hex, port_hex = local.split(":")
            if int(port_hex, 16) == port:
                return socket.inet_ntoa(bytes.fromhex(addr_hex)[::-1])
        time.sleep(0.05)
    return None


def start(sitl_bin: Path, port: int, *args: str) -> subprocess.Popen:
    return subprocess.Popen([str(sitl_bin), "--port", str(port), "--duration", "30", "--baud", "0", *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("args,want", [((), "127.0.0.1"), (("--listen", "0.0.0.0"), "0.0.0.0")])
def test_links_bind_loopback_unless_opened(sitl_bin, args, want):
    port = free_port()
    p = start(sitl_bin, port, *args)
    try:
        assert bound_address(port) == want
    finally:
        p.terminate()
        p.wait(timeout=10)


def test_a_bad_listen_address_is_refused_with_a_message(sitl_bin):
    p = subprocess.run([str(sitl_bin), "--port", str(free_port()), "--listen", "not.an.ip", "--duration", "1"],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and "cannot bind UDP not.an.ip" in p.stderr


def test_the_radio_serves_every_ground_station_that_talks(sitl_bin):
    port = free_port()
    p = start(sitl_bin, port)
    gcs = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(3)]
    try:
        for s in gcs:
            s.bind(("127.0.0.1", 0))
            s.settimeout(0.2)
        parsers = [Gcs() for _ in gcs]
        seen = [0, 0, 0]
        end = time.time() + 15
        while time.time() < end and min(seen) < 2:
            for k, s in enumerate(gcs):
                if seen[k] == 0:  # each announces itself until it hears the vehicle
                    s.sendto(Gcs(sysid=250 + k).heartbeat(), ("127.0.0.1", port))
                try:
                    data = s.recv(4096)
                except TimeoutError:
                    continue
                seen[k] += sum(m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1 for m in parsers[k].parse(data))
        # the first two keep hearing the vehicle after the third one talked last
        assert min(seen) >= 2, seen
    finally:
        for s in gcs:
            s.close()
        p.terminate()
        p.wait(timeout=10)
