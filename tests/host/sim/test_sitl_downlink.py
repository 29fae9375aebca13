"""FrameFilter (aerohook.sim.sitl_downlink) against pymavlink: a stream packed by
pymavlink's own senders (MAVLink 2, some frames signed), cut into chunks at arbitrary
points, gives after the filter exactly the wanted messages a full parse of the stream
finds, in order; bytes that start no MAVLink 2 frame (line noise, a MAVLink 1 frame)
turn the filter into a pass-through."""
from __future__ import annotations

import numpy as np

from aerohook.mavlink import dialect as mavlink_dialect
from aerohook.sim.sitl_downlink import FrameFilter

MAV = mavlink_dialect.load()
WANTED = {MAV.MAVLINK_MSG_ID_STATUSTEXT, MAV.MAVLINK_MSG_ID_COMMAND_ACK}


def _stream(rng: np.random.Generator, n: int, signed_from: int | None = None) -> bytes:
    out = bytearray()
    tx = MAV.MAVLink(None, srcSystem=1, srcComponent=1)
    for i in range(n):
        if signed_from is not None and i == signed_from:
            tx.signing.secret_key = bytes(range(32))
            tx.signing.link_id = 1
            tx.signing.sign_outgoing = True
        kind = rng.integers(4)
        if kind == 0:
            m = tx.statustext_encode(6, f"Mission: phase {i}".encode())
        elif kind == 1:
            m = tx.command_ack_encode(400 + i % 3, i % 5)
        elif kind == 2:
            m = tx.attitude_encode(i, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0)
        else:
            m = tx.heartbeat_encode(2, 12, 0, 0, 0)
        out += m.pack(tx)
    return bytes(out)


def _parse(chunks: list[bytes], flt: FrameFilter | None) -> list[tuple]:
    rx = MAV.MAVLink(None)
    rx.robust_parsing = True
    got = []
    for c in chunks:
        data = flt.feed(c) if flt is not None else c
        for m in rx.parse_buffer(data) or []:
            if m.get_msgId() in WANTED:
                got.append((m.get_type(), m.get_msgbuf()))
    return got


def _cut(data: bytes, rng: np.random.Generator) -> list[bytes]:
    cuts = np.sort(rng.choice(np.arange(1, len(data)), size=len(data) // 25, replace=False))
    return [data[a:b] for a, b in zip(np.concatenate(([0], cuts)), np.concatenate((cuts, [len(data)])))]


def test_wanted_frames_pass_whole_through_arbitrary_chunks():
    rng = np.random.default_rng(7)
    data = _stream(rng, 400, signed_from=250)
    chunks = _cut(data, rng)
    flt = FrameFilter(WANTED)
    filtered = _parse(chunks, flt)
    assert filtered == _parse(chunks, None) and len(filtered) > 150
    assert not flt.passthrough
    # the skipped frames were not handed on: fewer bytes reach the parser
    flt2 = FrameFilter(WANTED)
    assert sum(len(flt2.feed(c)) for c in chunks) < 0.8 * len(data)


def test_bytes_that_start_no_frame_switch_to_pass_through():
    rng = np.random.default_rng(8)
    head = _stream(rng, 20)
    noise = bytes([0x00, 0x55, 0xFE, 0x09, 0x13]) + b"line noise"
    tail = _stream(rng, 20)
    chunks = _cut(head + noise + tail, rng)
    flt = FrameFilter(WANTED)
    assert _parse(chunks, flt) == _parse(chunks, None)
    assert flt.passthrough
