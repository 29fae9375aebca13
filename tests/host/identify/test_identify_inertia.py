"""Inertia from parts (eq 4.1-4.3) against a direct sum over the point masses the parts
are made of, against Pinocchio's spatial-inertia algebra, and the physical checks."""
from __future__ import annotations

import json

import numpy as np
import pytest

import identify_gen as gen
from aerohook.cli import main


def run(capsys, *argv):
    rc = main(list(argv))
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_parts_match_the_point_cloud(tmp_path, capsys, seed):
    parts, m, c, J = gen.point_cloud_parts(seed)
    toml = gen.parts_toml(tmp_path / "parts.toml", parts, body="link1")
    rc, out, _ = run(capsys, "identify", "inertia", "--parts", str(toml), "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["mass"] == pytest.approx(m, abs=1e-12)
    assert np.allclose(d["com"], c, atol=1e-12, rtol=0)
    assert np.max(np.abs(np.asarray(d["inertia_com"]) - J)) < 1e-9


def test_against_pinocchio(tmp_path, capsys):
    pin = pytest.importorskip("pinocchio")
    parts, *_ = gen.point_cloud_parts(7, n_parts=4)
    total = pin.Inertia.Zero()
    for p in parts:
        R = gen.rpy_to_matrix(*p["rpy"])
        # the part's inertia about its CoM in its own frame, placed at its CoM with orientation R
        local = pin.Inertia(p["mass"], np.zeros(3), np.asarray(p["inertia"]))
        total += pin.SE3(R, np.asarray(p["com"])).act(local)
    toml = gen.parts_toml(tmp_path / "parts.toml", parts)
    rc, out, _ = run(capsys, "identify", "inertia", "--parts", str(toml), "--json")
    d = json.loads(out)
    assert d["mass"] == pytest.approx(total.mass, abs=1e-12)
    assert np.allclose(d["com"], total.lever, atol=1e-12)
    assert np.max(np.abs(np.asarray(d["inertia_com"]) - total.inertia)) < 1e-9


def test_the_thesis_base_from_four_motor_pods(tmp_path, capsys):
    """The default base inertia is an estimate: 4 motor pods at 0.225 m. A centre block and
    four point-mass pods give the closed-form diag(...) of the parallel-axis theorem."""
    a, mp, mc = 0.225 / np.sqrt(2), 0.08, 1.442 - 4 * 0.08
    Jc = np.diag([0.004, 0.004, 0.007])
    parts = [{"name": "core", "mass": mc, "com": [0, 0, 0], "inertia": Jc.tolist(), "rpy": [0, 0, 0.3]}]
    parts += [{"name": f"pod{i}", "mass": mp, "com": [sx * a, sy * a, 0.0], "inertia": np.zeros((3, 3)).tolist()}
              for i, (sx, sy) in enumerate([(1, -1), (-1, 1), (1, 1), (-1, -1)])]
    toml = gen.parts_toml(tmp_path / "base.toml", parts, body="base")
    rc, out, _ = run(capsys, "identify", "inertia", "--parts", str(toml), "--json")
    d = json.loads(out)
    Rz = gen.rpy_to_matrix(0, 0, 0.3)
    ref = Rz @ Jc @ Rz.T + np.diag([4 * mp * a * a, 4 * mp * a * a, 4 * mp * 0.225 ** 2])
    assert np.max(np.abs(np.asarray(d["inertia_com"]) - ref)) < 1e-12
    assert d["mass"] == pytest.approx(1.442)


@pytest.mark.parametrize("bad,msg", [
    ([[1e-4, 0, 0], [0, -1e-4, 0], [0, 0, 1e-4]], "positive definite"),
    ([[1e-4, 2e-5, 0], [0, 1e-4, 0], [0, 0, 1e-4]], "symmetric"),
    ([[1e-5, 0, 0], [0, 1e-5, 0], [0, 0, 5e-5]], "triangle inequality"),
])
def test_unphysical_part_is_refused(tmp_path, capsys, bad, msg):
    parts, *_ = gen.point_cloud_parts(0, n_parts=2)
    parts[1]["inertia"] = bad
    toml = gen.parts_toml(tmp_path / "p.toml", parts, body="link2")
    ov = tmp_path / "v.toml"
    rc, out, err = run(capsys, "identify", "inertia", "--parts", str(toml), "--write-vehicle", str(ov))
    assert rc == 2 and msg in err and len(err.strip().splitlines()) == 1
    assert out == "" and not ov.exists()


def test_missing_fields_and_bad_mass(tmp_path, capsys):
    (tmp_path / "a.toml").write_text('[[parts]]\nname = "x"\nmass = 0.1\ncom = [0, 0, 0]\n')
    rc, _, err = run(capsys, "identify", "inertia", "--parts", str(tmp_path / "a.toml"))
    assert rc == 2 and "missing inertia" in err
    (tmp_path / "b.toml").write_text('[[parts]]\nname = "x"\nmass = -1\ncom = [0, 0, 0]\n'
                                     'inertia = [[1e-4,0,0],[0,1e-4,0],[0,0,1e-4]]\n')
    rc, _, err = run(capsys, "identify", "inertia", "--parts", str(tmp_path / "b.toml"))
    assert rc == 2 and "mass must be > 0" in err
    (tmp_path / "c.toml").write_text("this is = not [toml")
    rc, _, err = run(capsys, "identify", "inertia", "--parts", str(tmp_path / "c.toml"))
    assert rc == 2 and "not valid TOML" in err
