"""`aerohook bench sitl`: one warm-up flight, at least 5 timed runs each paired with a
bare-plant run, the per-pair ratio and its median, the CPU-time factor; with --json
stdout holds one JSON document and nothing else (the firmware's boot lines go to
stderr). Benchmarks never gate: no figure is compared with a limit, only that the
figures are there, finite and consistent with each other."""
from __future__ import annotations

import json
import math
import statistics
import subprocess
import sys
from pathlib import Path

import pytest


AEROHOOK = str(Path(sys.executable).parent / "aerohook")  # the console script itself


def _bench(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([AEROHOOK, "bench", "sitl", *args], capture_output=True, text=True,
                          timeout=300)


def test_json_is_all_of_stdout_and_the_pairs_add_up():
    p = _bench("--json", "--duration", "0.3", "--no-breakdown")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)  # the whole of stdout, or this raises
    assert "flight application ready" in p.stderr and "flight application" not in p.stdout
    assert len(r["runs"]) == 5 and len(r["cpu_runs"]) == 5 and len(r["plant_runs"]) == 5
    assert r["warmup_s"] > 0
    for rtf, plant, ratio in zip(r["runs"], r["plant_runs"], r["pair_ratios"]):
        assert math.isfinite(ratio) and ratio > 0
        assert ratio == pytest.approx(plant / rtf, rel=1e-12)  # SITL step cost in bare-plant steps
    assert r["pair_ratio_median"] == pytest.approx(statistics.median(r["pair_ratios"]), rel=1e-12)
    assert r["median"] == pytest.approx(statistics.median(r["runs"]), rel=1e-12)
    assert r["cpu_median"] == pytest.approx(statistics.median(r["cpu_runs"]), rel=1e-12)


def test_text_keeps_its_lines_and_shows_the_ratio():
    p = _bench("--duration", "0.2", "--runs", "5")
    assert p.returncode == 0, p.stderr
    out = p.stdout
    for line in ("lockstep SITL at 1 kHz, compiled spans:", "us of wall time per 1 ms step",
                 "reference, one Python Sitl.step per 1 ms", "reference, bare plant, one C loop (ah_world_run)",
                 "bare-plant steps (median; per pair:", "CPU-time factor:", "warm-up flight",
                 "per-step cost, one timed run", "sensor noise drawn between spans (numpy)",
                 "Python between spans (plan, figures, link delivery)", "by kind: firmware"):
        assert line in out, out
    assert "flight application ready" not in out


@pytest.mark.parametrize("args", [("--runs", "3"), ("--duration", "0")])
def test_too_few_runs_or_no_duration_is_one_line_exit_2(args):
    p = _bench(*args)
    assert p.returncode == 2
    assert p.stdout == "" and len(p.stderr.strip().splitlines()) == 1, p.stderr
