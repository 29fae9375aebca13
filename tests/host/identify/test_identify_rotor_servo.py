"""Rotor (eq 3.23-3.27) and servo (eq 3.39, 4.4-4.5) identification recovers the constants
of data generated with them (identify_gen), the thesis's own included, through the CLI."""
from __future__ import annotations

import json

import numpy as np
import pytest

import identify_gen as gen
from aerohook.cli import main


def run_json(capsys, *argv) -> dict:
    rc = main([*argv, "--json"])
    out = capsys.readouterr().out
    assert rc == 0, out
    lines = [ln for ln in out.splitlines() if ln.strip()]
    assert len(lines) == 1, "exactly one JSON object on stdout"
    return json.loads(lines[0])


def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


@pytest.mark.parametrize("speed,thrust", [("omega_rad_s", "thrust_N"), ("rpm", "thrust_g"), ("rpm", "thrust_kgf")])
def test_rotor_recovers_the_thesis_constants(tmp_path, capsys, speed, thrust):
    k = gen.THESIS
    csv = gen.stand(tmp_path / "stand.csv", k["k_r"], k["k_t"], k["k_tau"], seed=3, speed=speed, thrust=thrust,
                    nan_rows=2)
    d = run_json(capsys, "identify", "rotor", "--csv", str(csv), "--plot", str(tmp_path / "fig"))
    assert rel(d["k_r"], k["k_r"]) < 0.01
    assert d["written"] == [str(tmp_path / "fig" / "rotor_fit.png")] and (tmp_path / "fig" / "rotor_fit.png").stat().st_size > 20_000
    assert rel(d["k_t"], k["k_t"]) < 0.02            # SI: newtons, whatever the scale's unit
    assert rel(d["k_tau"], k["k_tau"]) < 0.03
    assert d["skipped_nan"] == 2
    # the RMSE is the noise the generator put in (omega 5 rad/s, thrust 0.02 N, torque 2e-4 N m)
    assert d["rmse_k_r"] == pytest.approx(5.0, rel=0.15)
    # thrust: the scale's 0.02 N plus the tachometer's 5 rad/s through k_t omega^2 (2 k_t omega d_omega)
    w = k["k_r"] * np.arange(10, 101, 5.0)
    assert d["rmse_k_t"] == pytest.approx(np.sqrt(0.02 ** 2 + np.mean((2 * k["k_t"] * w * 5.0) ** 2)), rel=0.15)
    assert d["rmse_k_tau"] > 0 and d["std_err"]["k_t"] > 0
    assert set(d["worst_band"]) == {"k_r", "k_t", "k_tau"}


def test_rotor_other_constants_and_the_top_of_the_range(tmp_path, capsys):
    """A motor that saturates at the top (thesis 4.2: the fit is worse there): the
    residual pattern points at the top band."""
    rng = np.random.default_rng(1)
    u = np.repeat(np.arange(10.0, 101.0, 5.0), 4)
    w = 9.5 * u - 0.9 * np.maximum(0.0, u - 80.0) ** 2 + rng.normal(0, 2.0, u.size)
    f = 2.1e-5 * w ** 2 + rng.normal(0, 0.01, u.size)
    csv = gen.write_csv(tmp_path / "s.csv", ["throttle_pct", "omega_rad_s", "thrust_N"], np.column_stack([u, w, f]))
    d = run_json(capsys, "identify", "rotor", "--csv", str(csv))
    assert d["worst_band"]["k_r"]["throttle_pct"] == [77.5, 100.0]
    assert rel(d["k_t"], 2.1e-5) < 0.02              # fitted on the measured speed: unaffected
    assert d["k_tau"] is None and d["rmse_k_tau"] is None


@pytest.mark.parametrize("k_m,iota", [(gen.THESIS["k_m"], -0.05), (0.9, -0.12), (2.0, 0.0)])
def test_servo_deadband_fit(tmp_path, capsys, k_m, iota):
    csv = gen.servo(tmp_path / "c.csv", k_m, iota, seed=5)
    d = run_json(capsys, "identify", "servo", "--csv", str(csv), "--plot", str(tmp_path / "fig"))
    assert (tmp_path / "fig" / "servo_fit.png").stat().st_size > 20_000
    assert rel(d["k_m"], k_m) < 0.03
    assert abs(d["iota"] - iota) < 0.010
    assert d["rmse_deadband"] == pytest.approx(0.01, rel=0.3)


def test_servo_clipped_points_do_not_bias_the_slope(tmp_path, capsys):
    """A wide deadband: a plain affine fit through every point is pulled flat; the clipped fit is not."""
    csv = gen.servo(tmp_path / "c.csv", 1.402, -0.4, seed=2, n=80, i_max=1.2, sigma=0.005)
    d = run_json(capsys, "identify", "servo", "--csv", str(csv))
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    naive = np.polyfit(data[:, 0], data[:, 1], 1)[0]
    assert rel(naive, 1.402) > 0.05 and rel(d["k_m"], 1.402) < 0.03
    assert d["points_in_deadband"] > 10
