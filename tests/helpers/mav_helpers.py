"""Shared helpers for the MAVLink tests: a pymavlink ground station that builds and
parses frames with the aerohook dialect (the independent end of every exchange)."""
from __future__ import annotations

import struct
import tomllib
from pathlib import Path

import pytest

from aerohook.mavlink import dialect as mavlink_dialect

ROOT = Path(__file__).resolve().parents[2]
D = mavlink_dialect.load()


def tunables() -> list[dict]:
    """The [[tunable]] entries of the parameter file, read with tomllib (not our C table)."""
    with open(ROOT / "host" / "aerohook" / "data" / "params.toml", "rb") as fh:
        return tomllib.load(fh)["tunable"]


class Gcs:
    """pymavlink MAVLink object as a GCS (sysid 255): .enc builds frames, .parse decodes."""

    def __init__(self, sysid: int = 255, compid: int = 190, key: bytes | None = None, link_id: int = 0,
                 timestamp: int | None = None):
        self.mav = D.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.rx = D.MAVLink(None)
        self.rx.robust_parsing = True
        if key is not None:
            self.mav.signing.secret_key = key
            self.mav.signing.link_id = link_id
            self.mav.signing.sign_outgoing = True
            if timestamp is not None:
                self.mav.signing.timestamp = timestamp

    def frame(self, name: str, *args) -> bytes:
        msg = getattr(self.mav, f"{name}_encode")(*args)
        return msg.pack(self.mav)

    def heartbeat(self) -> bytes:
        return self.frame("heartbeat", D.MAV_TYPE_GCS, D.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def command(self, cmd: int, *params: float, target: int = 1) -> bytes:
        p = list(params) + [0.0] * (7 - len(params))
        return self.frame("command_long", target, 1, cmd, 0, *p)

    def parse(self, data: bytes) -> list:
        out = self.rx.parse_buffer(data) or []
        return [m for m in out if m is not None]


def bytewise_int(value: int, type_: int) -> float:
    """An integer parameter value packed byte-wise into param_value (MAVLink PARAM_VALUE: MAV_PARAM_TYPE bytewise encoding)."""
    fmt = {D.MAV_PARAM_TYPE_UINT8: "<I", D.MAV_PARAM_TYPE_INT32: "<i"}[type_]
    return struct.unpack("<f", struct.pack(fmt, value))[0]


def int_from_bytewise(value: float, type_: int) -> int:
    raw = struct.pack("<f", value)
    return struct.unpack("<i" if type_ == D.MAV_PARAM_TYPE_INT32 else "<I", raw)[0] & (
        0xFF if type_ == D.MAV_PARAM_TYPE_UINT8 else 0xFFFFFFFF)


@pytest.fixture(scope="module")
def fw(make_target):
    """aerohook.fw.mavlink over a freshly built libah_fw.so (import it into a test module)."""
    make_target("fwlib")
    from aerohook.fw import mavlink as fw_mavlink
    return fw_mavlink
