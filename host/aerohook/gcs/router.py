"""A small MAVLink router (what MAVProxy's --out and mavlink-router do): one vehicle
byte stream, any number of ground stations on UDP and TCP endpoints.

Endpoints (mavlink-router / MAVProxy spelling):
  udpout:HOST:PORT  send to a fixed address (a GCS listening there, e.g. QGC on 14550)
  udpin:[HOST:]PORT listen; every address that sent within ``peer_timeout`` gets the
                    vehicle's traffic (several GCSs on one port)
  tcpin:[HOST:]PORT listen for TCP connections, any number at once
HOST defaults to 127.0.0.1: nothing is reachable from another machine unless asked
(``0.0.0.0``). Everything the vehicle sends goes to every client; what a client sends
goes to the vehicle, cut into whole frames per client so two TCP streams never
interleave inside a frame. Non-blocking: call ``poll()`` and ``send()`` from the
simulation loop.
"""
from __future__ import annotations

import socket
import time
from dataclasses import dataclass, field

from ..mavlink.tlog import FrameSplitter

LOOPBACK = "127.0.0.1"


@dataclass
class Endpoint:
    kind: str                  # udpout, udpin, tcpin
    host: str
    port: int


def parse_endpoint(spec: str) -> Endpoint:
    """``udpout:HOST:PORT``, ``udpin:[HOST:]PORT`` or ``tcpin:[HOST:]PORT``; ValueError saying why."""
    kind, _, rest = spec.partition(":")
    host, _, port = rest.rpartition(":")
    if kind not in ("udpout", "udpin", "tcpin"):
        raise ValueError(f"endpoint {spec!r}: kind must be udpout, udpin or tcpin")
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"endpoint {spec!r}: no valid port")
    if kind == "udpout" and not host:
        raise ValueError(f"endpoint {spec!r}: udpout needs HOST:PORT")
    return Endpoint(kind, host or LOOPBACK, int(port))


@dataclass
class _Client:
    send: object               # callable(bytes)
    splitter: FrameSplitter = field(default_factory=FrameSplitter)
    last: float = 0.0


class Router:
    def __init__(self, endpoints: list[Endpoint], peer_timeout: float = 10.0) -> None:
        self.peer_timeout = peer_timeout
        self._udp: list[tuple[socket.socket, Endpoint]] = []
        self._tcp_listen: list[socket.socket] = []
        self._clients: dict[object, _Client] = {}      # key: (sock, addr) or a tcp socket
        for ep in endpoints:
            if ep.kind == "tcpin":
                s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                s.bind((ep.host, ep.port))
                s.listen(8)
                s.setblocking(False)
                self._tcp_listen.append(s)
                continue
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.setblocking(False)
            if ep.kind == "udpin":
                s.bind((ep.host, ep.port))
            else:
                addr = (ep.host, ep.port)
                self._clients[(s, addr)] = _Client(lambda d, s=s, a=addr: s.sendto(d, a), last=float("inf"))
            self._udp.append((s, ep))

    def clients(self) -> int:
        return len(self._clients)

    def poll(self) -> list[bytes]:
        """Whole frames the clients sent since the last call (accepts new TCP clients)."""
        now = time.monotonic()
        frames: list[bytes] = []
        for ls in self._tcp_listen:
            try:
                while True:
                    c, _ = ls.accept()
                    c.setblocking(False)
                    c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                    self._clients[c] = _Client(c.sendall, last=float("inf"))
            except (BlockingIOError, InterruptedError):
                pass
        for s, _ in self._udp:
            try:
                while True:
                    data, addr = s.recvfrom(65536)
                    cl = self._clients.setdefault((s, addr), _Client(lambda d, s=s, a=addr: s.sendto(d, a)))
                    cl.last = max(cl.last, now)
                    frames += cl.splitter.feed(data)
            except (BlockingIOError, InterruptedError, ConnectionRefusedError):
                pass
        for key in [k for k in self._clients if isinstance(k, socket.socket)]:
            try:
                data = key.recv(65536)
            except (BlockingIOError, InterruptedError):
                continue
            except OSError:
                data = b""
            if not data:  # closed by the client
                key.close()
                del self._clients[key]
                continue
            frames += self._clients[key].splitter.feed(data)
        for key in [k for k, c in self._clients.items() if now - c.last > self.peer_timeout]:
            del self._clients[key]  # a udpin peer that went quiet
        return frames

    def send(self, data: bytes) -> None:
        """The vehicle's bytes to every client (UDP in datagrams of at most 1 KiB)."""
        for key, cl in list(self._clients.items()):
            try:
                for k in range(0, len(data), 1024):
                    cl.send(data[k:k + 1024])
            except (BlockingIOError, InterruptedError, ConnectionRefusedError):
                pass  # a full or absent peer loses this chunk, as a radio would
            except OSError:
                if isinstance(key, socket.socket):
                    key.close()
                    del self._clients[key]

    def close(self) -> None:
        for s, _ in self._udp:
            s.close()
        for s in self._tcp_listen:
            s.close()
        for key in self._clients:
            if isinstance(key, socket.socket):
                key.close()
        self._clients.clear()
