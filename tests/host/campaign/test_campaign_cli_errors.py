"""`aerohook sim --scenario S --runs N`: bad input is a one-line error with a
non-zero exit and nothing written; a small campaign through the CLI writes its files."""
from __future__ import annotations

import json
import socket
import subprocess
import sys
from pathlib import Path

import pytest

AEROHOOK = str(Path(sys.executable).parent / "aerohook")


def sim(out: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([AEROHOOK, "sim", *args, "--out", str(out), "--no-progress"], capture_output=True,
                          text=True, timeout=120)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]   # closed again: nothing listens there


@pytest.mark.parametrize("args, words", [
    (("--scenario", "hover", "--runs", "0"), "--runs"),
    (("--scenario", "step", "--runs", "3"), "unknown campaign scenario"),
    (("--scenario", "hover", "--runs", "2", "--vary", "gravitas=0:1"), "unknown --vary parameter"),
    (("--scenario", "hover", "--runs", "2", "--vary", "payload_mass=0.1:0.3"), "without a pallet"),
    (("--scenario", "hover", "--runs", "2", "--vary", "wind=3:1"), "LO <= HI"),
    (("--scenario", "hover", "--runs", "2", "--vary", "wind"), "NAME=LO:HI"),
    (("--scenario", "hover", "--runs", "2", "--workers", "0"), "--workers"),
    (("--resume", "NOPE"), "not a campaign folder"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, args, words):
    args = tuple(str(tmp_path / "nope") if a == "NOPE" else a for a in args)
    out = tmp_path / "out"
    p = sim(out, *args)
    assert p.returncode == 2, p.stderr
    assert words in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert not (out / "runs.csv").exists()


def test_an_unreachable_scheduler_is_one_line(tmp_path):
    pytest.importorskip("distributed")
    p = sim(tmp_path / "out", "--scenario", "hover", "--runs", "2", "--scheduler", f"tcp://127.0.0.1:{free_port()}")
    assert p.returncode == 2 and "cannot reach the Dask scheduler" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert not (tmp_path / "out" / "runs.csv").exists()


def test_a_campaign_through_the_cli_writes_runs_summary_and_plots(tmp_path):
    out = tmp_path / "mc"
    p = sim(out, "--scenario", "hover", "--runs", "3", "--workers", "1", "--vary", "sensor_noise=0.5:3")
    assert p.returncode == 0, p.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["runs"] == 3 and 0 <= s["successes"] <= 3 and s["vary"] == {"sensor_noise": [0.5, 3.0]}
    lo, hi = s["success_rate_wilson_95"]
    assert 0.0 <= lo <= s["success_rate"] <= hi <= 1.0
    assert (out / "outcomes.png").exists() and (out / "sweep.png").exists()
    again = sim(out, "--scenario", "hover", "--runs", "3", "--workers", "1")
    assert again.returncode == 2 and "--resume" in again.stderr  # an existing campaign is not overwritten
