"""The thesis's chapter-6 dynamics experiments on the plant, with the outcomes the
thesis states asserted as numbers (signs, trends, conservation laws), and the CLI
writing a PNG and a CSV. Durations are the runners' own (1-1.2 s of flight; the
C plant runs them in a few tens of milliseconds)."""
from __future__ import annotations

import csv

import numpy as np
import pytest

from aerohook import cli, params
from aerohook.sim import scenarios as S

P = params.default()
D = P.to_dict()


@pytest.fixture(scope="module")
def runs() -> dict[str, S.ScenarioResult]:
    return {n: S.run(n) for n in S.names()}


def test_hover_thrust_balances_weight_about_the_base_com():
    from aerohook.sim import actuators

    for scale in (1.0, S.ARM_SCALE):
        prm = S.scale_arm(P, scale)
        f, t = actuators.rotor_wrench(S.hover_speeds(prm), params=prm)
        assert f[2] == pytest.approx(prm.total_mass * D["gravity"], rel=1e-12)
        assert np.allclose(t, 0.0, atol=1e-14)


def test_6_1_link_swings_down_base_drifts_plus_x(runs):
    r = runs["6.1"]
    o = r.outcome
    assert o["theta2_max"] - o["theta2_start"] > 0.3          # link 2 swings down towards hanging
    assert np.all(np.diff(r.xi[: len(r.t) // 2, 8]) > 0)      # ... monotonically at first
    assert o["x_end"] > 0.05 and o["vx_end"] > 0               # the base drifts +x
    assert o["pitch_end"] > 0                                  # tilted towards the arm (+x side down)
    assert np.max(np.abs(r.xi[:, 1])) < 1e-6                   # nothing happens sideways (xz-plane motion)
    assert np.max(np.abs(r.xi[:, 7])) < 1e-9


def test_6_2_base_yaws_against_link_1_and_holds_position(runs):
    r = runs["6.2"]
    o = r.outcome
    assert o["base_yaw_end"] < 0 < o["link1_yaw_end"]
    # angular momentum about z stays 0: I_base,z psi_base + I_arm,z psi_link = 0 with the
    # arm hanging on the joint-1 axis (link 2's rod axis y_L2 points along -z_B)
    i_arm = D["bodies"][1]["inertia"][2][2] + D["bodies"][2]["inertia"][1][1]
    i_base = D["bodies"][0]["inertia"][2][2]
    assert o["base_yaw_end"] / o["link1_yaw_end"] == pytest.approx(-i_arm / i_base, rel=0.02)
    assert o["base_position_max_dev"] < 1e-3
    # joint speed peaks, then settles: it saturates where the torque meets the joint
    # friction, (tau - c) / b, then the joint-1 stop brings it to rest
    s = D["servo"]
    assert o["theta1_dot_peak"] == pytest.approx((0.1 - s["coulomb"]) / s["viscous"], rel=0.01)
    assert o["t_peak"] < 0.5 * r.t[-1]
    assert abs(o["theta1_dot_end"]) < 0.01 * o["theta1_dot_peak"]
    assert abs(o["theta1_ddot_end"]) < 1.0
    assert o["theta1_end"] == pytest.approx(D["joints"]["max"][0], abs=0.01)


def test_6_3_base_drifts_minus_x_tilts_then_loses_altitude(runs):
    r = runs["6.3"]
    o = r.outcome
    e = r.euler()
    assert o["theta2_min"] < 0.2 < 1.5 < o["theta2_start"]    # link 2 swings down from +pi/2
    assert o["x_end"] < -0.05 and o["vx_end"] < 0 and r.nu_dot[-1, 0] < 0
    assert o["pitch_end"] < -0.1
    # altitude: only a wobble (< 2 cm) while the tilt is small, then a drop
    small_tilt = np.abs(e[:, 1]) < 0.1
    assert np.max(np.abs(r.xi[small_tilt, 2] - r.xi[0, 2])) < 0.02
    assert o["z_drop_end"] < -0.05 and o["vz_end"] < 0 and o["az_end"] < 0
    t_tilt = r.t[np.argmax(np.abs(e[:, 1]) > 0.1)]
    t_drop = r.t[np.argmax(r.xi[:, 2] < r.xi[0, 2] - 0.02)]
    assert t_drop > t_tilt


def test_6_1_and_6_3_mirror_each_other_in_sign():
    a, b = S.run("6.1", duration=0.6).outcome, S.run("6.3", duration=0.6, params=S.scale_arm(P, 1.0 / S.ARM_SCALE))
    b = b.outcome  # the same arm as 6.1 (6.3 scales it up; undo that)
    assert np.sign(a["x_end"]) == -np.sign(b["x_end"]) != 0
    # hover thrust is balanced about the base CoM, so the rotor asymmetry leaves no trace:
    # the two runs are exact mirror images in x
    assert a["x_end"] == pytest.approx(-b["x_end"], rel=1e-9)
    assert a["pitch_end"] == pytest.approx(-b["pitch_end"], rel=1e-9)


def test_6_4_link_rises_base_pitches_back_drifts_minus_x_and_falls(runs):
    r = runs["6.4"]
    o = r.outcome
    e = r.euler()
    assert o["theta2_end"] > 0.2                               # link 2 rises (towards -x_B)
    assert o["pitch_end"] < -0.1 and np.all(e[1:, 1] < 0)      # the base pitches the other way
    assert o["x_end"] < -0.05 and o["vx_end"] < 0
    assert o["az_end"] < -0.5 and o["vz_end"] < 0              # accelerates down
    assert o["theta2_dot_end"] < 0.5 * o["theta2_dot_peak"]    # the joint slows as it rises (gravity)


def test_unknown_scenario_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown scenario"):
        S.run("6.9")


def test_cli_writes_png_and_csv(tmp_path, capsys):
    png, csv_path = tmp_path / "s.png", tmp_path / "s.csv"
    assert cli.main(["scenario", "6.4", "--duration", "0.4", "--plot", str(png), "--csv", str(csv_path)]) == 0
    assert '"theta2_end"' in capsys.readouterr().out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20000
    with open(csv_path) as fh:
        rows = list(csv.DictReader(fh))
    t = np.array([float(x["t"]) for x in rows])
    th2 = np.array([float(x["theta2"]) for x in rows])
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.4) and np.all(np.diff(t) > 0)
    assert th2[-1] > th2[0]
    q = np.array([[float(x[k]) for k in ("qw", "qx", "qy", "qz")] for x in rows])
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-9)
