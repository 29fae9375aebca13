"""The firmware-in-the-loop pick-and-place under perturbations it was not tuned to:
one run per condition (campaign seed 19, run 0: the draws of ``aerohook sim --scenario
pick_and_place --sitl --runs N --seed 19`` with the same flags), each asserting success
and no crash from the World's truth (caught, carried, placed within 10 cm of the place
point, no tilt over 45 deg, no touchdown over 1 m/s, no foot on the pallet). The long
campaigns (20 runs per condition, the table) are ``aerohook bench robust``.

The seeds: campaign seed 19 for every condition, run index 0 (aerohook.campaign.spec
draws from (19, 0); aerohook.sim.perturb draws wind heading, gust time, bias axis and
pallet direction from (19, 0, 2)); the two regression runs, runs that failed before the
fix their docstrings name, give their run index there."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

SEED = 19
AEROHOOK = str(Path(sys.executable).parent / "aerohook")
BIAS_AT = 19.5  # mid-carry of the nominal mission


def _fly(perturb: dict, run: int = 0) -> dict:
    from aerohook.campaign.runner import run_one
    from aerohook.campaign.spec import CampaignSpec
    from aerohook.sim.perturb import Perturbations

    spec = CampaignSpec("pick_and_place", runs=run + 1, seed=SEED, sitl=True,
                        perturb=Perturbations.from_dict(perturb).to_dict()).validate()
    return run_one(spec, run)


def _ok(row: dict) -> None:
    assert row["success"], row["reason"]
    assert not row["reason"].startswith("crash")


def test_gusts(make_target):
    """3 m/s mean wind, 1 m/s turbulence per horizontal axis, a 3 m/s 1-cosine gust."""
    row = _fly({"wind": (3.0, 1.0, 3.0)})
    _ok(row)
    assert row["wind_mean_m_s"] == 3.0 and row["wind_gust_m_s"] == 3.0


def test_gusts_the_lift_waits_for_the_hook_over_the_handle(make_target):
    """Run 11 of the gust campaign (seed 19; wind from 100 deg, nearly across the loop's
    plane). The base held its fine tolerance over the pallet while the turbulence carried
    the hook, 0.3 m below it, 2.6 cm across the loop's plane just as the lift began
    (the loop takes it within +-2 cm): the hook rose beside the bar, "not caught". The
    lift now starts only when the estimated hook is over the handle and staying there."""
    row = _fly({"wind": (3.0, 1.0, 3.0)}, run=11)
    _ok(row)
    assert abs(row["wind_heading_rad"] - 1.7439) < 1e-3   # the draw this docstring describes


def test_all_at_half_strength_the_relock_never_takes_a_mirror_pose(make_target):
    """Run 19 of the half-strength campaign (seed 19). The 0.025 rad/s bias step left
    the attitude 2-3 deg off with a covariance that did not admit it, so every frame was
    gated; the tenth, which relocked the filter onto the camera ungated, was a marker
    pose taken for its mirror solution (pi about the marker's x axis): the estimate
    turned upside down, the attitude-limit failsafe's level descent flipped the vehicle
    (180 deg, 3.4 m/s). A relock now needs consecutive gated frames that agree."""
    from aerohook.sim.perturb import Perturbations

    every = Perturbations(wind=(3.0, 1.0, 3.0), gyro_bias_step=(0.05, BIAS_AT), camera_latency=0.2, camera_hz=5.0,
                          camera_flips=0.10, pallet_offset=0.3).scaled(0.5)
    _ok(_fly(every.to_dict(), run=19))


def test_camera_5hz_with_flips(make_target):
    _ok(_fly({"camera_hz": 5.0, "camera_flips": 0.10}))


def test_pallet_offset_caught_with_the_camera_through_the_cli(tmp_path, make_target):
    """The pallet 0.3 m from where the mission is told (the companion's LANDING_TARGET in
    the loop): caught and placed; summary.json keeps the contract's fields."""
    out = tmp_path / "po"
    p = subprocess.run([AEROHOOK, "sim", "--scenario", "pick_and_place", "--sitl", "--runs", "1", "--seed", str(SEED),
                        "--workers", "1", "--no-progress", "--pallet-offset", "0.3", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["perturbations"] == {"pallet_offset": 0.3}
    assert s["crashes"] == 0 and s["success_rate"] == 1.0, s["failures"]
    assert s["failure_reasons"] == {}
    rows = (out / "runs.csv").read_text().splitlines()
    header = rows[0].split(",")
    r = dict(zip(header, rows[1].split(",")))
    assert abs((float(r["pallet_offset_dx_m"]) ** 2 + float(r["pallet_offset_dy_m"]) ** 2) ** 0.5 - 0.3) < 1e-9


def test_gyro_bias_step_mid_carry(make_target):
    """0.05 rad/s about an axis drawn per run, 19.5 s into the flight (the nominal carry
    runs ~16.9 s to ~22.8 s). Needs the estimator's bias continuity."""
    _ok(_fly({"gyro_bias_step": (0.05, BIAS_AT)}))


def test_camera_latency_200ms_stamped(make_target):
    """Frames arrive 200 ms after exposure, stamped with it. Needs delayed fusion."""
    _ok(_fly({"camera_latency": 0.2}))


def test_all_at_half_strength(make_target):
    from aerohook.sim.perturb import Perturbations

    every = Perturbations(wind=(3.0, 1.0, 3.0), gyro_bias_step=(0.05, BIAS_AT), camera_latency=0.2, camera_hz=5.0,
                          camera_flips=0.10, pallet_offset=0.3).scaled(0.5)
    assert every.pallet_offset == 0.15 and every.gyro_bias_step == (0.025, BIAS_AT)
    assert 5.0 < every.camera_hz < 30.0   # the frame interval halfway between 30 Hz's and 5 Hz's
    _ok(_fly(every.to_dict()))


@pytest.mark.parametrize("flag, value, words", [
    ("--wind", "3,1", "MEAN,TURB,GUST"),
    ("--wind", "3,-1,3", ">= 0"),
    ("--gyro-bias-step", "0.05", "RAD_S@T"),
    ("--gyro-bias-step", "nan@3", "RAD_S"),
    ("--camera-latency", "-0.1", "--camera-latency"),
    ("--camera-hz", "0", "--camera-hz"),
    ("--camera-flips", "1.5", "probability"),
    ("--pallet-offset", "inf", "--pallet-offset"),
])
def test_bad_perturbations_are_one_line_exit_2_nothing_written(tmp_path, flag, value, words):
    out = tmp_path / "out"
    p = subprocess.run([AEROHOOK, "sim", "--scenario", "pick_and_place", "--sitl", "--runs", "2", f"{flag}={value}",
                        "--out", str(out), "--no-progress"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stderr
    assert words in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert not out.exists()


def test_perturbations_need_the_firmware_in_the_loop(tmp_path):
    p = subprocess.run([AEROHOOK, "sim", "--scenario", "pick_and_place", "--runs", "2", "--wind", "3,1,3",
                        "--out", str(tmp_path / "o"), "--no-progress"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "--sitl" in p.stderr and len(p.stderr.strip().splitlines()) == 1
