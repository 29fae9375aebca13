"""The mission's description is declared once (firmware/src/mission/mission_description.h)
and everything else takes it from there: the MAVLink upload (AH_PICK_PLACE_MISSION of
firmware/mavlink/aerohook.xml and the AH_MISSION_UPLOAD_FIELDS list the node and the flight
app copy with), the host C API (mission_api.h) and Python (cffi, the SITL's MissionPlan).
The header, the dialect XML and the firmware's sources are read here as text, each on
its own, so a second declaration or a field the message and the struct disagree on fails."""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

fw_mission = pytest.importorskip("aerohook.fw.mission")

ROOT = Path(__file__).resolve().parents[3]
HEADER = ROOT / "firmware" / "src" / "mission" / "mission_description.h"


def _declared() -> dict[str, int]:
    """field -> length (1 scalar, 3 vector) as the header declares them"""
    body = re.search(r"typedef struct ah_mission_description \{(.*?)\}", HEADER.read_text(), re.S).group(1)
    body = re.sub(r"/\*.*?\*/", "", body, flags=re.S)
    return {m.group(1): int(m.group(2) or 1) for m in re.finditer(r"double (\w+)(?:\[(\d+)\])?;", body)}


def _message_fields() -> dict[str, int]:
    root = ET.parse(ROOT / "firmware" / "mavlink" / "aerohook.xml").getroot()
    (msg,) = [m for m in root.iter("message") if m.get("name") == "AH_PICK_PLACE_MISSION"]
    out = {}
    for f in msg.iter("field"):
        if not f.get("name").startswith("target_"):
            n = re.search(r"\[(\d+)\]", f.get("type"))
            out[f.get("name")] = int(n.group(1)) if n else 1
    return out


def test_python_sees_the_declared_fields_in_their_order():
    ffi, _ = fw_mission._lib()
    fields = ffi.typeof("ahmis_description_t").fields
    assert [name for name, _ in fields] == list(_declared())
    for name, f in fields:
        assert (f.type.length if f.type.kind == "array" else 1) == _declared()[name], name


def test_the_upload_message_carries_description_fields_and_the_copy_list_names_them_all():
    declared, sent = _declared(), _message_fields()
    assert sent and all(declared.get(k) == n for k, n in sent.items()), (sent, declared)
    vio = (ROOT / "firmware" / "src" / "mavlink" / "vehicle_io.h").read_text()
    macro = re.search(r"#define AH_MISSION_UPLOAD_FIELDS\(V3, S\) \\\n(.*)", vio).group(1)
    listed = {m.group(2): 3 if m.group(1) == "V3" else 1 for m in re.finditer(r"\b(V3|S)\((\w+)\)", macro)}
    assert listed == sent


def test_no_other_firmware_file_declares_the_description():
    """a struct with pallet[3], pallet_yaw and place[3] exists once in the firmware"""
    pattern = re.compile(r"double\s+pallet\[3\][^;]*;\s*(?://[^\n]*|/\*.*?\*/)?\s*double\s+pallet_yaw", re.S)
    found = [p.relative_to(ROOT).as_posix() for d in ("firmware/src", "firmware/hostlib")
             for p in (ROOT / d).rglob("*.h") if pattern.search(p.read_text())]
    assert found == ["firmware/src/mission/mission_description.h"]


def test_the_sitl_plan_defaults_are_the_firmware_defaults():
    from aerohook.sim.sitl_mission import MissionPlan

    plan, d = MissionPlan(), fw_mission.default_description()
    for k in _message_fields():
        if k in ("pallet_mass", "speed_xy"):
            assert getattr(plan, k) == 0.0  # zero asks the firmware for its default
        else:
            want = tuple(d[k]) if isinstance(d[k], list) else d[k]
            assert getattr(plan, k) == want, k
