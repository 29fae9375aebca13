"""Our dialect's ids against every dialect the pymavlink wheel ships: no message or
command id in use elsewhere, in blocks no other dialect touches; and a minute of the
flying SITL's full-rate telemetry (the USB link's tlog) read with ardupilotmega
(MAVProxy's default dialect) without one BAD_DATA."""
from __future__ import annotations

import json
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from aerohook.mavlink import dialect as mavlink_dialect
from flying_sitl import AEROHOOK

STANDARD = {"PROTOCOL_VERSION"}  # a common message the wheel's XML lacks, defined with its standard id


def _ids(xml: Path) -> tuple[dict[int, str], dict[int, str]]:
    root = ET.parse(xml).getroot()
    msgs = {int(m.get("id")): m.get("name") for m in root.iter("message")}
    cmds = {int(e.get("value")): e.get("name") for en in root.iter("enum") if en.get("name") == "MAV_CMD"
            for e in en.iter("entry")}
    return msgs, cmds


def test_no_id_of_ours_is_used_by_any_shipped_dialect():
    import pymavlink

    ours_m, ours_c = _ids(mavlink_dialect.xml_path())
    ours_m = {i: n for i, n in ours_m.items() if n not in STANDARD}
    assert ours_m and ours_c
    shipped = sorted((Path(pymavlink.__file__).parent / "dialects" / "v20").glob("*.xml"))
    assert len(shipped) >= 15 and any(x.name == "ardupilotmega.xml" for x in shipped)
    blocks_m = {i // 100 for i in ours_m}
    blocks_c = {i // 100 for i in ours_c}
    for xml in shipped:
        try:
            msgs, cmds = _ids(xml)
        except ET.ParseError:
            continue
        assert not set(msgs) & set(ours_m), f"{xml.name} uses message ids {sorted(set(msgs) & set(ours_m))}"
        assert not set(cmds) & set(ours_c), f"{xml.name} uses command ids {sorted(set(cmds) & set(ours_c))}"
        assert not {i // 100 for i in msgs} & blocks_m, f"{xml.name} uses our message block"
        assert not {i // 100 for i in cmds} & blocks_c, f"{xml.name} uses our command block"
        for i, n in msgs.items():  # our copy of a standard message: same id, same name
            if n in STANDARD:
                assert i == 300


def test_a_minute_of_telemetry_has_no_bad_data_for_ardupilotmega(make_target, tmp_path):
    make_target("fwlib")
    # a minute of the flying SITL's scripted flight (arming, climb, hover, arm motion),
    # run flat out: the USB telemetry it logs is what a ground station reads
    out = subprocess.run([AEROHOOK, "sim", "--duration", "60", "--no-progress", "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["armed_at_s"] is not None and summary["hover_samples"] > 0   # it flew
    from pymavlink import mavutil

    m = mavutil.mavlink_connection(str(tmp_path / "o" / "flight.tlog"), dialect="ardupilotmega", robust_parsing=True)
    counts: dict[str, int] = {}
    first = last = None
    while True:
        msg = m.recv_msg()
        if msg is None:
            break
        counts[msg.get_type()] = counts.get(msg.get_type(), 0) + 1
        last = msg._timestamp
        first = last if first is None else first
    assert last - first > 59.5 and counts.get("HEARTBEAT", 0) >= 59 and sum(counts.values()) > 10000
    assert counts.get("BAD_DATA", 0) == 0, counts.get("BAD_DATA")
    # our own messages reach it as unknown ids, not as ICAROUS_* or garbage
    assert not any(k.startswith("ICAROUS") for k in counts), counts
    assert counts.get("UNKNOWN_44800", 0) > 1000, counts
