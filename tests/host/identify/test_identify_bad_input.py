"""Bad input: one line on stderr, exit status 2, nothing written (no overlay, no plots)."""
from __future__ import annotations

import numpy as np
import pytest

import identify_gen as gen
from aerohook.cli import main


def refused(capsys, tmp_path, *argv) -> str:
    ov, figs = tmp_path / "vehicle.toml", tmp_path / "figs"
    rc = main([*argv, "--write-vehicle", str(ov), "--plot", str(figs), "--json"])
    cap = capsys.readouterr()
    assert rc == 2, cap
    assert cap.out == "" and len(cap.err.strip().splitlines()) == 1
    assert not ov.exists() and not figs.exists()
    return cap.err


def test_missing_and_misnamed_columns_list_the_expected_names(tmp_path, capsys):
    csv = gen.write_csv(tmp_path / "s.csv", ["throttle", "omega_rad_s", "thrust_N"], [[10, 100, 0.1]] * 8)
    err = refused(capsys, tmp_path, "identify", "rotor", "--csv", str(csv))
    assert "throttle_pct [% 0..100]" in err and "thrust_g [g]" in err and "rpm [rev/min]" in err
    csv = gen.write_csv(tmp_path / "c.csv", ["current_mA", "torque_Nm"], [[1, 1]] * 8)
    err = refused(capsys, tmp_path, "identify", "servo", "--csv", str(csv))
    assert "current_A [A]" in err
    csv = gen.write_csv(tmp_path / "r.csv", ["t_s", "gx", "gy", "gz", "ax", "ay"], [[0] * 6] * 80)
    assert "az [m/s^2]" in refused(capsys, tmp_path, "calibrate", "imu", "--input", str(csv))


def test_mixed_units(tmp_path, capsys):
    csv = gen.write_csv(tmp_path / "s.csv", ["throttle_pct", "rpm", "thrust_N", "thrust_g"], [[10, 100, 0.1, 10]] * 8)
    assert "mixed units" in refused(capsys, tmp_path, "identify", "rotor", "--csv", str(csv))
    csv = gen.write_csv(tmp_path / "t.csv", ["throttle_pct", "rpm", "omega_rad_s", "thrust_N"], [[10, 1, 1, 1]] * 8)
    assert "mixed units" in refused(capsys, tmp_path, "identify", "rotor", "--csv", str(csv))


def test_too_few_points_and_nan_rows(tmp_path, capsys):
    csv = gen.stand(tmp_path / "s.csv", 11.783, 1.07e-5, None, throttles=[20, 40], repeats=1)
    assert "too few" in refused(capsys, tmp_path, "identify", "rotor", "--csv", str(csv))
    rows = [[u, 11.8 * u, float("nan")] for u in range(10, 100, 10)]
    csv = gen.write_csv(tmp_path / "n.csv", ["throttle_pct", "omega_rad_s", "thrust_N"], rows)
    err = refused(capsys, tmp_path, "identify", "rotor", "--csv", str(csv))
    assert "0 usable rows (9 skipped for NaN" in err
    csv = gen.servo(tmp_path / "c.csv", 1.4, -0.05, n=3)
    assert "at least" in refused(capsys, tmp_path, "identify", "servo", "--csv", str(csv))


def test_corrupt_files(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_bytes(b"\xff\xfe\x00garbage\x00\x81")
    assert "cannot read" in refused(capsys, tmp_path, "identify", "rotor", "--csv", str(bad))
    txt = tmp_path / "t.csv"
    txt.write_text("current_A,torque_Nm\n0.1,0.2\n0.2,abc\n0.3,0.4\n0.4,0.5\n0.5,0.6\n")
    assert "line 3" in refused(capsys, tmp_path, "identify", "servo", "--csv", str(txt))
    assert "no such file" in refused(capsys, tmp_path, "calibrate", "mag", "--input", str(tmp_path / "nope.csv"))
    tl = tmp_path / "x.tlog"
    tl.write_bytes(np.random.default_rng(0).bytes(5000))
    assert "no usable" in refused(capsys, tmp_path, "calibrate", "imu", "--input", str(tl))


def test_an_existing_overlay_survives_a_refused_run(tmp_path, capsys):
    ov = tmp_path / "vehicle.toml"
    csv = gen.servo(tmp_path / "c.csv", 1.402, -0.05)
    assert main(["identify", "servo", "--csv", str(csv), "--write-vehicle", str(ov)]) == 0
    before = ov.read_text()
    csv = gen.rest(tmp_path / "r.csv", [0, 0, 0], [0, 0, 0], [1e-3] * 3, [1e-2] * 3, seconds=10, spin=(4, 5, 0.5))
    capsys.readouterr()
    assert main(["calibrate", "imu", "--input", str(csv), "--write-vehicle", str(ov)]) == 2
    assert ov.read_text() == before


@pytest.mark.parametrize("argv", [["identify", "rotor"], ["identify", "inertia"], ["calibrate", "mag"]])
def test_a_missing_source_is_a_usage_error(capsys, argv):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
