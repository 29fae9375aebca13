"""The single default parameter file: the default vehicle's values and the documented layout (docs/conventions.md, Parameters),
checked against physics (hover throttle, DH geometry) rather than copied output."""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from aerohook import params, rotation

ROOT = Path(__file__).resolve().parents[3]


def test_spec_section6_layout():
    d = params.default().to_dict()
    assert d["gravity"] == 9.80665
    assert [b["name"] for b in d["bodies"]] == ["base", "link1", "link2"]
    for b in d["bodies"]:
        assert set(b) >= {"name", "mass", "com", "inertia"}
        assert np.asarray(b["inertia"]).shape == (3, 3)
    assert len(d["dh"]) == 3 and all(set(r) >= {"alpha", "a", "d", "theta_offset"} for r in d["dh"])
    r = d["rotors"]
    assert np.asarray(r["positions"]).shape == (4, 3) and r["spin"] == [1, 1, -1, -1]
    assert {"k_r", "k_t", "k_tau"} <= set(r)


def test_total_mass_and_k_t_unit_fix_give_hover_at_51_percent():
    p = params.default()
    assert p.total_mass == pytest.approx(1.582, abs=1e-9)
    # kgf fit of the thesis times g: four rotors must lift the vehicle at ~51 % (SPEC)
    assert p["rotors"]["k_t"] == pytest.approx(1.095e-6 * 9.80665, rel=2e-3)
    assert p.hover_throttle() == pytest.approx(51.0, abs=0.1)
    thrust_max = 4 * p["rotors"]["k_t"] * (p["rotors"]["k_r"] * 100.0) ** 2
    assert thrust_max / (p.total_mass * p["gravity"]) == pytest.approx(3.8, abs=0.1)


def test_dh_table_hangs_the_hook_straight_down_and_points_it_aft_at_plus_90_deg():
    p = params.default().to_dict()
    arm = p["arm"]
    hook = rotation.dh_chain(p["dh"], [0.0, 0.0])[-1]
    np.testing.assert_allclose(hook[:3, 3], [0, 0, -(arm["l0"] + arm["l1"] + arm["l2"])], atol=1e-15)
    hook = rotation.dh_chain(p["dh"], [0.0, math.pi / 2])[-1]
    np.testing.assert_allclose(hook[:3, 3], [-arm["l2"], 0, -(arm["l0"] + arm["l1"])], atol=1e-15)
    # joint 1 turns about +z_B, joint 2 about +y_B at theta_1 = 0
    frames = rotation.dh_chain(p["dh"], [0.0, 0.0])
    np.testing.assert_allclose(frames[0][:3, 2], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(frames[1][:3, 2], [0, 1, 0], atol=1e-15)


def test_rotor_positions_are_the_arms_minus_the_com_offset():
    pos = np.asarray(params.default()["rotors"]["positions"])
    geometric = np.array([[1, -1], [-1, 1], [1, 1], [-1, -1]]) * 0.159
    np.testing.assert_allclose(pos[:, :2], geometric - [0.004, -0.002], atol=1e-12)


def test_c_struct_round_trip_and_validation():
    p = params.default()
    c = p.to_c()
    assert c.k_t == p["rotors"]["k_t"] and c.bodies[2].com[1] == 0.12
    bad = p.to_dict()
    bad["bodies"][1]["mass"] = -1.0
    with pytest.raises(ValueError, match="mass"):
        params.Params.from_dict(bad)


def test_firmware_defaults_are_generated_from_the_same_file(tmp_path):
    out = tmp_path / "vehicle_default.c"
    subprocess.run([sys.executable, str(ROOT / "tools" / "gen_params_c.py"),
                    str(ROOT / "host" / "aerohook" / "data" / "params.toml"), str(out)], check=True)
    text = out.read_text()
    d = params.default().to_dict()
    assert f"p->k_t = {d['rotors']['k_t']!r};" in text
    assert f"p->bodies[0].mass = {d['bodies'][0]['mass']!r};" in text


def _scalar_paths(ctype, prefix: str = ""):
    """Every scalar field of a cffi struct type, as ``bodies[1].com[2]`` (read from the
    header through cffi, not from the mapping table)."""
    if ctype.kind == "struct":
        for name, field in ctype.fields:
            yield from _scalar_paths(field.type, f"{prefix}.{name}" if prefix else name)
    elif ctype.kind == "array":
        for i in range(ctype.length):
            yield from _scalar_paths(ctype.item, f"{prefix}[{i}]")
    else:
        yield prefix


def test_the_one_mapping_table_fills_every_field_of_the_vehicle_struct_once():
    from aerohook.core.ffi import ffi
    from aerohook.vehicle_fields import assignments

    want = set(_scalar_paths(ffi.typeof("ah_vehicle_t")))
    got = [field for field, _ in assignments(params.default().to_dict())]
    assert len(got) == len(set(got)), "a field is assigned twice"
    assert set(got) == want


def test_python_struct_and_firmware_defaults_hold_the_same_numbers(tmp_path):
    """to_c() and the generated C defaults, compared field by field through the C
    struct that cffi reads back (the generated file is parsed, not the table)."""
    import re

    out = tmp_path / "vehicle_default.c"
    subprocess.run([sys.executable, str(ROOT / "tools" / "gen_params_c.py"),
                    str(ROOT / "host" / "aerohook" / "data" / "params.toml"), str(out)], check=True)
    c_values = dict(re.findall(r"p->(\S+) = (\S+);", out.read_text()))
    p = params.default().to_c()
    for path, text in c_values.items():
        obj = p
        for name, idx in re.findall(r"(\w+)|\[(\d+)\]", path):
            obj = obj[int(idx)] if idx else getattr(obj, name)
        assert obj == float(text), path
    from aerohook.core.ffi import ffi

    assert len(c_values) == len(list(_scalar_paths(ffi.typeof("ah_vehicle_t"))))


def test_the_controller_gains_header_is_generated_from_the_parameter_file(tmp_path):
    """shared_c's default gains are the tunables of params.toml: the header in the tree
    is what the generator writes from the file now (`make` rewrites it; a hand edit or a
    stale copy fails here), and each macro is the tunable's default in C units."""
    import re

    out = tmp_path / "ah_control_defaults.h"
    subprocess.run([sys.executable, str(ROOT / "tools" / "gen_params_c.py"), "--gains",
                    str(ROOT / "host" / "aerohook" / "data" / "params.toml"), str(out)], check=True)
    header = ROOT / "shared_c" / "include" / "aerohook" / "ah_control_defaults.h"
    assert header.read_text() == out.read_text(), "run: make shared_c/include/aerohook/ah_control_defaults.h"
    tun = {t["name"]: t["default"] for t in params.default().to_dict()["tunable"]}
    macros = dict(re.findall(r"#define AH_CTRL_(\w+) (\S+)", out.read_text()))
    assert float(macros["TILT_MAX"]) == pytest.approx(math.radians(tun["TILT_MAX"]), abs=1e-15)
    for name, text in macros.items():
        if name != "TILT_MAX":
            assert float(text) == tun[name], name
    assert "ah_control_defaults.h" in (ROOT / "shared_c").joinpath(*_control_c()).read_text()
    # the joint gains, feed-forward bits, camera noise and throttle range: macro -> tunable
    others = {m: (t, v) for m, v, t in re.findall(r"#define (AH_(?!CTRL_)\w+) (\S+)  /\* (\w+) ", out.read_text())}
    assert {t for t, _ in others.values()} == {"JNT_KP", "JNT_KD", "JNT_KI", "JNT_VEL_MAX", "JNT_ACC_MAX",
                                               "UAM_FF", "EST_CAM_STD", "EST_CAM_ATT_STD",
                                               "ESC_THR_MIN", "ESC_THR_MAX"}
    for macro, (name, text) in others.items():
        assert float(text) == tun[name], macro


def test_the_flight_defaults_in_c_are_the_tunables_of_the_parameter_file():
    """what ah_arm_default_gains, ah_uam_init, ah_est_default_params and ah_alloc_init
    put in their structs is the tunable's default read from params.toml here"""
    from aerohook.core.ffi import ffi, lib

    tun = {t["name"]: t["default"] for t in params.default().to_dict()["tunable"]}
    v = params.default().to_c()
    arm = ffi.new("ah_arm_gains_t *")
    assert lib.ah_arm_default_gains(v, arm) == 0
    for j in range(2):
        assert (arm.kp[j], arm.kd[j], arm.ki[j], arm.vel_max[j], arm.acc_max[j]) == (
            tun["JNT_KP"], tun["JNT_KD"], tun["JNT_KI"], tun["JNT_VEL_MAX"], tun["JNT_ACC_MAX"])
    uam = ffi.new("ah_uam_ctrl_t *")
    assert lib.ah_uam_init(uam, v) == 0
    assert uam.ff == tun["UAM_FF"] == lib.AH_UAM_FF_BASE | lib.AH_UAM_FF_JOINT
    assert (uam.alloc.u_min, uam.alloc.u_max) == (tun["ESC_THR_MIN"], tun["ESC_THR_MAX"])
    est = ffi.new("ah_est_params_t *")
    lib.ah_est_default_params(v, est)
    assert (est.cam_pos_sigma, est.cam_att_sigma) == (tun["EST_CAM_STD"], tun["EST_CAM_ATT_STD"])


def _control_c() -> tuple[str, ...]:
    """ah_control.c wherever shared_c/src keeps it (flight/ or flat)."""
    (path,) = (ROOT / "shared_c" / "src").rglob("ah_control.c")
    return path.relative_to(ROOT / "shared_c").parts
