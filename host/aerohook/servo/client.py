"""Protocol 2.0 master over a Transport: PING, READ, WRITE, broadcast PING, each with a
deadline computed from the baud rate (e-manual "Protocol 2.0": instruction / status
packet layout, error byte, broadcast ID 0xFE).

Framing (CRC-16, byte stuffing, the streaming parser) is the simulators' independent
Protocol 2.0 implementation; tests check every packet this master sends against
ROBOTIS's dynamixel-sdk."""
from __future__ import annotations

import time
from dataclasses import dataclass

from .dxl_packet import BROADCAST_ID, STATUS, FrameParser, packet
from .transport import Transport

PING, READ, WRITE = 0x01, 0x02, 0x03

# XH430-W210 control table (e-manual): EEPROM (writable with torque off), then RAM
ADDR_MODEL, ADDR_FIRMWARE, ADDR_ID, ADDR_BAUD, ADDR_RETURN_DELAY = 0, 6, 7, 8, 9
ADDR_TORQUE_ENABLE, ADDR_PRESENT_POSITION = 64, 132
MODEL_XH430_W210 = 1010  # Model Number (address 0) of the XH430-W210; the firmware drives this one
MODEL_NAMES = {MODEL_XH430_W210: "XH430-W210"}

#: Baud Rate register (8) codes of the X series
BAUD_BY_CODE = {0: 9600, 1: 57600, 2: 115200, 3: 1_000_000, 4: 2_000_000, 5: 3_000_000, 6: 4_000_000,
                7: 4_500_000}
CODE_BY_BAUD = {b: c for c, b in BAUD_BY_CODE.items()}
#: scan order: the factory rate first, then the firmware's, then the rest
SCAN_ORDER = (57600, 4_000_000, 1_000_000, 115200, 2_000_000, 3_000_000, 4_500_000, 9600)

ERRORS = {1: "result fail", 2: "instruction error", 3: "CRC error", 4: "data range error",
          5: "data length error", 6: "data limit error", 7: "access error"}

RETURN_DELAY_MAX_US = 508  # 254 x 2 us: the longest a servo may wait before answering


class NoReply(Exception):
    """Nothing (valid) came back before the deadline."""


class Collision(Exception):
    """Replies for one ID were corrupt or doubled: more than one servo answers at that ID."""


@dataclass
class Status:
    dxl_id: int
    error: int
    params: bytes

    @property
    def error_text(self) -> str:
        num = self.error & 0x7F
        text = ERRORS.get(num, f"error {num}") if num else ""
        if self.error & 0x80:
            text = (text + ", " if text else "") + "hardware alert"
        return text


class DxlClient:
    def __init__(self, transport: Transport, margin_s: float = 0.05) -> None:
        self.t = transport
        # USB adapters deliver in bursts: the FTDI latency timer is 16 ms by default, and the
        # dynamixel-sdk allows two of them + 2 ms per packet; the pass-through adds a MAVLink
        # round trip
        self.margin_s = margin_s
        self.sent: list[bytes] = []  # every instruction packet, for the tests and -v

    # ------------------------------------------------------------ timing
    def byte_s(self) -> float:
        return 10.0 / self.t.baud  # 8N1

    def _budget(self, tx_len: int, rx_len: int, n_replies: int = 1) -> float:
        return (tx_len + n_replies * rx_len) * self.byte_s() + n_replies * RETURN_DELAY_MAX_US * 1e-6 + self.margin_s

    # ------------------------------------------------------------ transactions
    def _send(self, dxl_id: int, inst: int, params: bytes, rx_len: int, n_replies: int = 1) -> float:
        """Sends one instruction; returns the deadline for its replies."""
        pkt = packet(dxl_id, inst, params)
        budget = self._budget(len(pkt), rx_len, n_replies)
        self.t.discard_input()  # stale bytes belong to nobody
        # the bus time alone: a pass-through collects that long on the far side
        self.t.write(pkt, budget - self.margin_s)
        self.sent.append(pkt)
        return time.monotonic() + budget

    def _collect(self, deadline: float, want_id: int | None, ids: set[int] | None = None,
                 settle_s: float = 0.0) -> tuple[list[Status], int]:
        """Status packets until the deadline (or the first one when want_id is given).

        Returns the packets and how many framed packets failed their CRC."""
        parser = FrameParser()
        got: list[Status] = []
        bad = 0
        while True:
            data = self.t.read(deadline)
            if not data:
                return got, bad
            for f in parser.feed(data):
                if not f.crc_ok:
                    bad += 1
                    continue
                if f.inst != STATUS or not f.params:
                    continue  # an echo of our own packet (adapters without half-duplex echo cancel)
                if ids is not None and f.dxl_id not in ids:
                    continue
                got.append(Status(f.dxl_id, f.params[0], bytes(f.params[1:])))
            if want_id is not None and got:
                # wait a little longer: a second servo with the same ID answers within its return delay
                end = time.monotonic() + settle_s
                more = self.t.read(min(deadline, end)) if settle_s > 0 else b""
                for f in parser.feed(more):
                    if not f.crc_ok:
                        bad += 1
                    elif f.inst == STATUS and f.params and (ids is None or f.dxl_id in ids):
                        got.append(Status(f.dxl_id, f.params[0], bytes(f.params[1:])))
                return got, bad

    def transact(self, dxl_id: int, inst: int, params: bytes, rx_params: int,
                 accept_ids: set[int] | None = None, retries: int = 0) -> Status:
        """One instruction and its status packet; a silent servo is asked ``retries`` more times
        (a lost reply, as the firmware's bus does; never for writes whose effect moves the servo)."""
        ids = accept_ids or {dxl_id}
        settle = 2 * (RETURN_DELAY_MAX_US * 1e-6 + (11 + rx_params) * self.byte_s())
        for attempt in range(retries + 1):
            deadline = self._send(dxl_id, inst, params, 11 + rx_params)
            got, bad = self._collect(deadline, dxl_id, ids, settle)
            if len(got) > 1 or (got and bad):
                raise Collision(f"two replies for ID {dxl_id}")
            if bad and not got:
                raise Collision(f"corrupt reply for ID {dxl_id}")
            if got:
                return got[0]
        raise NoReply(f"ID {dxl_id}: no reply at {self.t.baud} bps")

    def ping(self, dxl_id: int) -> Status:
        return self.transact(dxl_id, PING, b"", 3, retries=1)

    def read(self, dxl_id: int, addr: int, length: int) -> Status:
        st = self.transact(dxl_id, READ, bytes([addr & 0xFF, addr >> 8, length & 0xFF, length >> 8]), length,
                           retries=1)
        if not (st.error & 0x7F) and len(st.params) != length:
            raise NoReply(f"ID {dxl_id}: {len(st.params)} bytes instead of {length}")
        return st

    def write(self, dxl_id: int, addr: int, data: bytes, accept_ids: set[int] | None = None,
              retries: int = 0) -> Status:
        return self.transact(dxl_id, WRITE, bytes([addr & 0xFF, addr >> 8]) + bytes(data), 0, accept_ids, retries)

    def broadcast_ping(self, max_id: int = 252) -> tuple[list[Status], int]:
        """Every servo answers a broadcast PING in turn; the window covers one status packet
        and the longest return delay per possible ID up to max_id (the dynamixel-sdk's
        broadcastPing window). Returns the replies (ID order) and the corrupt packets seen."""
        deadline = self._send(BROADCAST_ID, PING, b"", 14, max(1, min(max_id, 252) + 1))
        got, bad = self._collect(deadline, None)
        return sorted(got, key=lambda s: s.dxl_id), bad
