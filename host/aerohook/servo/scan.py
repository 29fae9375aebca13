"""Which servos answer where: a broadcast PING at each standard rate, then for every ID
that answered a READ of its identity (model, firmware, ID, baud) and of Present
Position. Two servos sharing an ID answer a PING with identical bytes (a clean
packet), but their positions differ and the overlapping replies break the CRC: that
ID is reported as a collision instead of as one servo."""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Callable, Iterable

from .client import (ADDR_MODEL, ADDR_PRESENT_POSITION, BAUD_BY_CODE, MODEL_NAMES, SCAN_ORDER, Collision, DxlClient,
                     NoReply)


@dataclass
class Found:
    baud: int
    dxl_id: int
    model: int | None = None
    firmware: int | None = None
    baud_code: int | None = None
    collision: bool = False      # more than one servo answers at this ID and rate
    error: str = ""              # what went wrong reading its identity

    @property
    def model_name(self) -> str:
        if self.model is None:
            return "?"
        return MODEL_NAMES.get(self.model, f"model {self.model}")

    def describe(self) -> str:
        if self.collision:
            return f"ID {self.dxl_id} at {self.baud} bps: COLLISION (more than one servo answers at this ID)"
        fw = f", firmware {self.firmware}" if self.firmware is not None else ""
        err = f" ({self.error})" if self.error else ""
        return f"ID {self.dxl_id} at {self.baud} bps: {self.model_name}{fw}{err}"


@dataclass
class ScanResult:
    found: list[Found] = field(default_factory=list)
    seconds_per_baud: dict[int, float] = field(default_factory=dict)

    def to_json(self) -> dict:
        return {"servos": [dict(asdict(f), model_name=f.model_name) for f in self.found],
                "seconds_per_baud": {str(b): round(s, 4) for b, s in self.seconds_per_baud.items()}}


def identify(client: DxlClient, baud: int, dxl_id: int) -> Found:
    f = Found(baud, dxl_id)
    try:
        st = client.read(dxl_id, ADDR_MODEL, 9)  # model (2), model info (4), firmware, ID, baud rate
        if st.error & 0x7F:
            f.error = st.error_text
            return f
        p = st.params
        f.model, f.firmware, f.baud_code = p[0] | p[1] << 8, p[6], p[8]
        if BAUD_BY_CODE.get(f.baud_code) != baud:
            f.error = f"its Baud Rate register says code {f.baud_code}"
        client.read(dxl_id, ADDR_PRESENT_POSITION, 4)  # differs between two servos: exposes a collision
    except Collision:
        f.collision = True
    except NoReply as exc:
        f.error = f"answered PING but not READ ({exc})"
    return f


def scan(client: DxlClient, bauds: Iterable[int] = SCAN_ORDER, max_id: int = 252,
         progress: Callable[[int], None] | None = None) -> ScanResult:
    """Every standard rate in turn; the port is left at the last rate tried."""
    res = ScanResult()
    for baud in bauds:
        t0 = time.monotonic()
        client.t.set_baud(baud)
        replies, bad = client.broadcast_ping(max_id)
        ids = sorted({r.dxl_id for r in replies})
        for dxl_id in ids:
            res.found.append(identify(client, baud, dxl_id))
        if bad and not ids:
            # only corrupt packets: servos answering over one another, none readable
            res.found.append(Found(baud, -1, collision=True, error=f"{bad} corrupt replies to a broadcast PING"))
        res.seconds_per_baud[baud] = time.monotonic() - t0
        if progress is not None:
            progress(baud)
    return res
