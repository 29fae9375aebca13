"""Vehicle overlays: every command writes into one overlay; the overlay loads as the
vehicle (aerohook.params.load_vehicle), flies in `aerohook sim` with the firmware in
the loop, and `aerohook param push` round-trips it against the SITL firmware."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import identify_gen as gen
from aerohook import params
from aerohook.cli import main
from sitl_udp import free_port

AEROHOOK = str(Path(sys.executable).parent / "aerohook")
# a new propeller and battery: 30 % more thrust per (rad/s)^2, a faster motor
NEW = {"k_r": 13.0, "k_t": 1.3 * 1.0738e-5, "k_tau": 2.1e-7, "k_m": 1.25, "iota": -0.08}
# a longer link 2 in {L2}: a 0.24 m carbon tube along y (a thin rod) and a 6 g hook at its end
LINK2 = [{"name": "tube", "mass": 0.015, "com": [0.0, 0.12, 0.0],
          "inertia": [[0.015 * 0.24 ** 2 / 12, 0, 0], [0, 2e-7, 0], [0, 0, 0.015 * 0.24 ** 2 / 12]]},
         {"name": "hook", "mass": 0.006, "com": [0.0, 0.24, 0.0], "inertia": [[2e-7, 0, 0], [0, 2e-7, 0], [0, 0, 2e-7]],
          "rpy": [0.0, 0.0, 0.7]}]


def identified_overlay(tmp_path: Path, capsys) -> Path:
    ov = tmp_path / "vehicle.toml"
    stand = gen.stand(tmp_path / "stand.csv", NEW["k_r"], NEW["k_t"], NEW["k_tau"], seed=11)
    curve = gen.servo(tmp_path / "servo.csv", NEW["k_m"], NEW["iota"], seed=12)
    body = gen.parts_toml(tmp_path / "link2.toml", LINK2, body="link2")
    rest = gen.rest(tmp_path / "rest.csv", [0.01, -0.02, 0.005], [0.05, 0.02, -0.08], [2e-3] * 3, [2e-2] * 3,
                    seconds=20)
    D = np.eye(3) + 0.05 * np.array([[1, 0.3, 0], [0, -0.5, 0.2], [0.1, 0, 0.4]])
    mag = gen.mag_csv(tmp_path / "mag.csv", gen.mag_samples([20e-6, -10e-6, 5e-6], D, 48e-6, seed=1))
    for argv in (["identify", "rotor", "--csv", str(stand)], ["identify", "servo", "--csv", str(curve)],
                 ["identify", "inertia", "--parts", str(body)], ["calibrate", "imu", "--input", str(rest)],
                 ["calibrate", "mag", "--input", str(mag)]):
        assert main([*argv, "--write-vehicle", str(ov)]) == 0
    capsys.readouterr()
    return ov


def test_one_overlay_collects_every_result(tmp_path, capsys):
    ov = identified_overlay(tmp_path, capsys)
    prm = params.load_vehicle(ov)
    r, s = prm["rotors"], prm["servo"]
    assert r["k_r"] == pytest.approx(NEW["k_r"], rel=0.01) and r["k_t"] == pytest.approx(NEW["k_t"], rel=0.02)
    assert r["k_tau"] == pytest.approx(NEW["k_tau"], rel=0.03)
    assert s["k_m"] == pytest.approx(NEW["k_m"], rel=0.03) and abs(s["iota"] - NEW["iota"]) < 0.01
    link2 = prm["bodies"][2]
    c = (0.015 * 0.12 + 0.006 * 0.24) / 0.021       # the CoM along y; x, z moments by the parallel axis
    ixx = 0.015 * 0.24 ** 2 / 12 + 0.015 * (0.12 - c) ** 2 + 2e-7 + 0.006 * (0.24 - c) ** 2
    assert link2["mass"] == pytest.approx(0.021) and link2["com"] == pytest.approx([0.0, c, 0.0])
    assert np.max(np.abs(np.asarray(link2["inertia"]) - np.diag([ixx, 4e-7, ixx]))) < 1e-9
    cal = prm["calibration"]
    assert np.allclose(cal["gyro_bias"], [0.01, -0.02, 0.005], atol=1e-4)
    assert np.asarray(cal["mag_soft_iron"]).shape == (3, 3)
    # the rest of the vehicle is the default one
    assert prm["bodies"][0] == params.default()["bodies"][0]
    # hover throttle of the identified vehicle (eq 3.24): slower than the thesis vehicle's 51 %
    assert prm.hover_throttle() == pytest.approx(math.sqrt(prm.total_mass * 9.80665 / 4 / NEW["k_t"]) / NEW["k_r"],
                                                 rel=0.02)


def test_the_overlay_flies_in_sim(tmp_path, capsys, make_target):
    make_target("fwlib")
    ov = identified_overlay(tmp_path, capsys)
    out = tmp_path / "sim"
    rc = main(["sim", "--vehicle", str(ov), "--duration", "7", "--out", str(out), "--no-progress"])
    capsys.readouterr()
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    fw = summary["vehicle"]["firmware_params"]
    assert fw["ROT_KT"] == pytest.approx(NEW["k_t"], rel=0.02) and "CAL_GYR_XOFF" not in fw
    assert summary["position_rms_m"] < 0.02 and summary["attitude_rms_deg"] < 1.0
    # the simulated vehicle is the overlay's: at hover the ESC pulses carry its hover throttle
    from aerohook.mavlink.tlog import read_messages

    prm = params.load_vehicle(ov)
    pulses = [np.mean([m.servo1_raw, m.servo2_raw, m.servo3_raw, m.servo4_raw])
              for m in read_messages(out / "flight.tlog", ["SERVO_OUTPUT_RAW"]) if m._timestamp > 4.0]
    assert (np.median(pulses) - 1000.0) / 10.0 == pytest.approx(prm.hover_throttle(), abs=2.0)
    assert abs(prm.hover_throttle() - params.default().hover_throttle()) > 8.0


def test_scenario_accepts_the_overlay(tmp_path, capsys):
    ov = identified_overlay(tmp_path, capsys)
    rc = main(["scenario", "6.1", "--vehicle", str(ov), "--duration", "0.5"])
    assert rc == 0 and json.loads(capsys.readouterr().out)["scenario"] == "6.1"
    bad = tmp_path / "bad.toml"
    bad.write_text("overlay = 1\n[rotors]\nk_q = 3.0\n")
    capsys.readouterr()
    assert main(["scenario", "6.1", "--vehicle", str(bad)]) == 2  # the CLI's error boundary: one line, exit 2
    assert "k_q" in capsys.readouterr().err


def test_param_push_round_trips_against_the_sitl(tmp_path, capsys, make_target, repo_root):
    make_target("sitl")
    ov = identified_overlay(tmp_path, capsys)
    port = free_port()
    proc = subprocess.Popen([str(repo_root / "build" / "sitl" / "aerohook_sitl"), "--port", str(port), "--link", "usb",
                             "--duration", "60", "--speed", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    link = f"udpout:127.0.0.1:{port}"
    try:
        out = subprocess.run([AEROHOOK, "param", "push", str(ov), "--link", link, "--json"], capture_output=True,
                             text=True, timeout=60)
        assert out.returncode == 0, out.stderr
        res = json.loads(out.stdout)
        from aerohook.identify import vehicle_overlay

        want, host_only = vehicle_overlay.to_params(vehicle_overlay.read(ov))
        assert set(res["set"]) == set(want) and len(want) == 20 and res["refused"] == {}
        for k, v in want.items():
            assert res["set"][k] == pytest.approx(v, rel=1e-6, abs=1e-12)   # float32 on the wire
        assert "bodies.link2" in host_only and "imu.gyro_noise_density" in host_only
        got = subprocess.run([AEROHOOK, "param", "get", "ROT_KT", "--link", link], capture_output=True, text=True,
                             timeout=30)
        assert float(got.stdout.split()[1]) == pytest.approx(want["ROT_KT"], rel=1e-6)
        # an out-of-range value is refused by the vehicle and reported (exit 1), the rest is set
        bad = tmp_path / "bad.json"
        bad.write_text(json.dumps({"CAL_GYR_XOFF": 2.0, "ROT_KR": 12.5}))
        out = subprocess.run([AEROHOOK, "param", "push", str(bad), "--link", link, "--json"], capture_output=True,
                             text=True, timeout=60)
        res = json.loads(out.stdout)
        assert out.returncode == 1 and "CAL_GYR_XOFF" in res["refused"] and res["set"]["ROT_KR"] == 12.5
    finally:
        proc.kill()
        proc.wait(timeout=10)
    # a file that is not an overlay: exit 2 before the link is touched
    (tmp_path / "x.toml").write_text("a = 1\n")
    out = subprocess.run([AEROHOOK, "param", "push", str(tmp_path / "x.toml"), "--link", "udpout:127.0.0.1:9"],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 2 and "not a vehicle overlay" in out.stderr


@pytest.mark.parametrize("sitl", [False, True])
def test_flight_scenarios_accept_the_overlay(tmp_path, capsys, make_target, sitl):
    if sitl:
        make_target("fwlib")
    ov = identified_overlay(tmp_path, capsys)
    out = tmp_path / "step"
    rc = main(["sim", "--scenario", "step", "--vehicle", str(ov), "--out", str(out), *(["--sitl"] if sitl else [])])
    capsys.readouterr()
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["vehicle"] == str(ov) and s["overshoot"] < 0.1 and s["settling_s"] < 3.0
    capsys.readouterr()
    assert main(["sim", "--scenario", "pick_and_place", "--vehicle", str(ov), "--out", str(out)]) == 2
    assert "pick_and_place" in capsys.readouterr().err
