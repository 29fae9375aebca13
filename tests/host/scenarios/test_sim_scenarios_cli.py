"""`aerohook sim --scenario NAME` runs issue 8's flight scenarios and writes their
figures to summary.json (the scenario physics is tested in test_scenarios_flight.py)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

AEROHOOK = str(Path(sys.executable).parent / "aerohook")


def sim(tmp_path: Path, *args: str) -> dict:
    out = subprocess.run([AEROHOOK, "sim", *args, "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads((tmp_path / "summary.json").read_text())


def test_step_scenario_meets_the_issue_limits(tmp_path):
    s = sim(tmp_path, "--scenario", "step")
    assert s["scenario"] == "step" and s["overshoot"] < 0.10 and s["settling_s"] < 3.0


def test_pick_and_place_runs_are_counted(tmp_path):
    s = sim(tmp_path, "--scenario", "pick_and_place", "--runs", "2", "--seed", "5")
    assert s["runs"] == 2 and s["successes"] + len(s.get("failures", [])) >= 2 - s["crashes"]
    assert s["crashes"] == 0 and s["success_rate"] == s["successes"] / 2


def test_bad_runs_is_refused(tmp_path):
    out = subprocess.run([AEROHOOK, "sim", "--scenario", "pick_and_place", "--runs", "0", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode != 0 and "--runs" in out.stderr
