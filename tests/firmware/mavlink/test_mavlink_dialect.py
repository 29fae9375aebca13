"""The aerohook MAVLink dialect (firmware/mavlink/aerohook.xml) on the Python side, and
the parameter table generator that feeds the firmware's parameter protocol."""
from __future__ import annotations

import importlib.util
import time
import xml.etree.ElementTree as ET

import pytest

from aerohook import params
from aerohook.mavlink import dialect as mavlink_dialect
from helpers.mav_helpers import ROOT, tunables


def test_dialect_ids_private_units_given():
    root = ET.parse(mavlink_dialect.xml_path()).getroot()
    msgs = root.find("messages").findall("message")
    assert {m.get("name") for m in msgs} >= {"AH_JOINT_STATE", "AH_JOINT_TARGET", "AH_HIL_JOINT_SENSOR",
                                            "AH_ESTIMATOR_HEALTH"}
    unitless = {"innovation_ratio"}
    for m in msgs:
        if m.get("name") == "PROTOCOL_VERSION":  # the standard message, absent from the wheel's XML
            continue
        assert 44800 <= int(m.get("id")) < 44900
        for f in m.findall("field"):
            if f.get("type").startswith("float") and f.get("name") not in unitless:
                assert f.get("units"), f"{m.get('name')}.{f.get('name')} has no units"


def test_generated_on_demand_equals_the_build(tmp_path, monkeypatch):
    mod = mavlink_dialect.load()
    monkeypatch.setenv("AEROHOOK_CACHE", str(tmp_path))
    path = mavlink_dialect._generate(mavlink_dialect.xml_path())
    spec = importlib.util.spec_from_file_location("aerohook_dialect_copy", path)
    fresh = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fresh)
    for msg_id in (0, 22, 76, 44800, 44801, 44802, 44803, 44804):
        assert fresh.mavlink_map[msg_id].crc_extra == mod.mavlink_map[msg_id].crc_extra
    assert mod.MAVLINK_MSG_ID_AH_JOINT_STATE == 44800


def test_mavutil_connection_with_the_dialect():
    rx = mavlink_dialect.connect("udpin:127.0.0.1:0")
    port = rx.port.getsockname()[1]
    tx = mavlink_dialect.connect(f"udpout:127.0.0.1:{port}", source_system=7)
    tx.mav.ah_joint_state_send(123, [0.1, -0.2], [0.3, 0.4], [0.5, 0.6], [0.7, 0.8], 3, 1)
    end, got = time.time() + 3, None
    while time.time() < end and got is None:
        got = rx.recv_match(type="AH_JOINT_STATE", blocking=True, timeout=0.2)
    assert got is not None and got.get_srcSystem() == 7 and got.time_usec == 123
    assert list(got.position) == pytest.approx([0.1, -0.2]) and got.torque_enabled == 3


def _gen():
    spec = importlib.util.spec_from_file_location("gen_param_table", ROOT / "tools" / "gen_param_table.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


GOOD = '[[tunable]]\nname = "A_B"\ntype = "real32"\nunit = "s"\nmin = 0.0\nmax = 2.0\ndefault = 1.0\ndescription = "x"\n'


@pytest.mark.parametrize("change, why", [
    (("default = 1.0", "default = 3.0"), "min <= default <= max"),
    (('name = "A_B"', 'name = "ABCDEFGHIJKLMNOPQ"'), "1-16 chars"),
    (('type = "real32"', 'type = "float"'), "type must be"),
    (("min = 0.0", 'min = "a"'), "finite"),
    (('type = "real32"\nunit = "s"\nmin = 0.0\nmax = 2.0\ndefault = 1.0',
      'type = "uint8"\nunit = "s"\nmin = 0.0\nmax = 2.0\ndefault = 1.5'), "integer"),
])
def test_generator_rejects_bad_entries(tmp_path, change, why):
    f = tmp_path / "p.toml"
    f.write_text(GOOD.replace(*change))
    with pytest.raises(SystemExit, match=why):
        _gen().generate(str(f))
    f.write_text(GOOD + GOOD)
    with pytest.raises(SystemExit, match="duplicate"):
        _gen().generate(str(f))


def test_generator_output_and_params_keep_the_tunables():
    c, h = _gen().generate(str(ROOT / "host" / "aerohook" / "data" / "params.toml"))
    table = tunables()
    assert f"#define AH_PARAM_COUNT {len(table)}" in h
    for i, t in enumerate(table):
        assert f"#define AH_PARAM_{t['name']} {i}" in h and f'{{"{t["name"]}",' in c
    assert params.default().to_dict()["tunable"] == table
