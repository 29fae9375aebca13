"""A small MAVLink router (what MAVProxy's --out and mavlink-router do): one vehicle
byte stream, any number of ground stations on UDP and TCP endpoints.

Endpoints (mavlink-router / MAVProxy spelling):
  udpout:HOST:PORT  send to a fixed address (a GCS listening there, e.g. QGC on 14550)
  udpin:[HOST:]PORT listen; every address that sent within ``peer_timeout`` gets the
                    vehicle's traffic (several GCSs on one port)
  tcpin:[HOST:]PORT listen for TCP connections, any number at once
HOST defaults to 127.0.0.1: nothing is reachable from another machine unless asked
(``0.0.0.0``). What a client sends goes to the vehicle, cut into whole frames per
client so two TCP streams never interleave inside a frame; each client is known by
the (sysid, compid) pairs its frames carry. What the vehicle sends goes to every
client, except a frame addressed to one system (target_system, and target_component
unless 0, as mavlink-router routes): that goes to the clients that system spoke
from, so a COMMAND_ACK, PARAM_VALUE or mission item reaches the station that asked
(to every client while no one has spoken with those ids). Non-blocking: call
``poll()`` and ``send()`` from the caller's loop.
"""
from __future__ import annotations

import re
import socket
import struct
import time
from dataclasses import dataclass, field

from ..mavlink.tlog import FrameSplitter

LOOPBACK = "127.0.0.1"
_DATAGRAM = 1024  # bytes of whole frames per UDP datagram (one frame if it is longer)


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


_TARGETS: dict[int, tuple[int, int | None]] | None = None


def _target_offsets() -> dict[int, tuple[int, int | None]]:
    """msgid -> payload offsets of target_system and target_component (None: no such
    field), from the wire layout of every message in our dialect (common.xml included)."""
    global _TARGETS
    if _TARGETS is None:
        from ..mavlink import dialect as mavlink_dialect

        D = mavlink_dialect.load()
        table: dict[int, tuple[int, int | None]] = {}
        for msgid, cls in D.mavlink_map.items():
            names = list(cls.ordered_fieldnames)
            if "target_system" not in names:
                continue
            tokens = re.findall(r"\d*[a-zA-Z?]", cls.unpacker.format.lstrip("<"))
            if len(tokens) != len(names):
                continue  # a layout this reader does not follow: broadcast it
            off = {n: struct.calcsize("<" + "".join(tokens[:k])) for k, n in enumerate(names)}
            table[msgid] = (off["target_system"], off.get("target_component"))
        _TARGETS = table
    return _TARGETS


def frame_ids(frame: bytes) -> tuple[int, int, int]:
    """(msgid, sysid, compid) of a MAVLink 1 or 2 frame."""
    if frame[0] == 0xFD:
        return frame[7] | frame[8] << 8 | frame[9] << 16, frame[5], frame[6]
    return frame[5], frame[3], frame[4]


def frame_target(frame: bytes) -> tuple[int, int]:
    """(target_system, target_component) a frame is addressed to; (0, 0) = broadcast.
    MAVLink 2 truncates trailing zero bytes of the payload: a missing byte is 0."""
    msgid = frame_ids(frame)[0]
    offs = _target_offsets().get(msgid)
    if offs is None:
        return 0, 0
    start, length = (10, frame[1]) if frame[0] == 0xFD else (6, frame[1])

    def byte(off: int | None) -> int:
        return frame[start + off] if off is not None and off < length else 0

    return byte(offs[0]), byte(offs[1])


@dataclass
class _Client:
    send: object               # callable(bytes)
    datagrams: bool            # UDP: whole frames per datagram
    splitter: FrameSplitter = field(default_factory=FrameSplitter)
    last: float = 0.0
    ids: set = field(default_factory=set)   # (sysid, compid) this client's frames carried
    frames_in: int = 0
    frames_out: int = 0


class Router:
    def __init__(self, endpoints: list[Endpoint], peer_timeout: float = 10.0) -> None:
        self.peer_timeout = peer_timeout
        self._udp: list[tuple[socket.socket, Endpoint]] = []
        self._tcp_listen: list[socket.socket] = []
        self._clients: dict[object, _Client] = {}      # key: (sock, addr) or a tcp socket
        self._vehicle = FrameSplitter()
        self.routed = 0      # vehicle frames sent to the asking clients only
        try:
            for ep in endpoints:
                self._open(ep)
        except OSError:
            self.close()
            raise

    def _open(self, ep: Endpoint) -> None:
        if ep.kind == "tcpin":
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            self._tcp_listen.append(s)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind((ep.host, ep.port))
            s.listen(8)
            s.setblocking(False)
            return
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._udp.append((s, ep))
        s.setblocking(False)
        if ep.kind == "udpin":
            s.bind((ep.host, ep.port))
        else:
            addr = (ep.host, ep.port)
            self._clients[(s, addr)] = _Client(lambda d, s=s, a=addr: s.sendto(d, a), True, last=float("inf"))

    def clients(self) -> int:
        return len(self._clients)

    def stats(self) -> list[dict]:
        """Per client: its ids and the frames it sent / was sent."""
        return [{"ids": sorted(c.ids), "frames_in": c.frames_in, "frames_out": c.frames_out}
                for c in self._clients.values()]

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
                    self._clients[c] = _Client(c.sendall, False, last=float("inf"))
            except (BlockingIOError, InterruptedError):
                pass
        for s, _ in self._udp:
            try:
                while True:
                    data, addr = s.recvfrom(65536)
                    cl = self._clients.get((s, addr))
                    if cl is None:
                        cl = self._clients[(s, addr)] = _Client(lambda d, s=s, a=addr: s.sendto(d, a), True)
                    cl.last = max(cl.last, now)
                    frames += self._from_client(cl, data)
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
            frames += self._from_client(self._clients[key], data)
        for key in [k for k, c in self._clients.items() if now - c.last > self.peer_timeout]:
            del self._clients[key]  # a udpin peer that went quiet
        return frames

    @staticmethod
    def _from_client(cl: _Client, data: bytes) -> list[bytes]:
        got = cl.splitter.feed(data)
        for f in got:
            _, sysid, compid = frame_ids(f)
            cl.ids.add((sysid, compid))
        cl.frames_in += len(got)
        return got

    def _addressees(self, frame: bytes) -> list[_Client] | None:
        """The clients a vehicle frame is for; None = all."""
        tsys, tcomp = frame_target(frame)
        if tsys == 0:
            return None
        to = [c for c in self._clients.values()
              if any(s == tsys and (tcomp == 0 or c_ == tcomp) for s, c_ in c.ids)]
        return to or None

    def send(self, data: bytes) -> None:
        """The vehicle's bytes (any cut of its stream): each whole frame to its clients."""
        frames = self._vehicle.feed(data)
        if not frames or not self._clients:
            return
        out: dict[int, list[bytes]] = {}
        everyone = list(self._clients.values())
        for f in frames:
            to = self._addressees(f) if len(everyone) > 1 else None
            if to is not None and len(to) < len(everyone):
                self.routed += 1
            for cl in to or everyone:
                out.setdefault(id(cl), []).append(f)
        for key, cl in list(self._clients.items()):
            mine = out.get(id(cl))
            if not mine:
                continue
            cl.frames_out += len(mine)
            try:
                if cl.datagrams:
                    for chunk in _pack(mine):
                        cl.send(chunk)
                else:
                    cl.send(b"".join(mine))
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


def _pack(frames: list[bytes]) -> list[bytes]:
    """Whole frames into datagrams of at most _DATAGRAM bytes (a longer frame alone)."""
    out, cur = [], b""
    for f in frames:
        if cur and len(cur) + len(f) > _DATAGRAM:
            out.append(cur)
            cur = b""
        cur += f
    if cur:
        out.append(cur)
    return out
