"""``aerohook bench robust``: the firmware-in-the-loop pick-and-place under each
perturbation the stack was not tuned to, alone and all at half strength together, as
campaigns of ``--runs`` runs each (seeded, ``aerohook sim --scenario pick_and_place
--sitl --runs N`` with the same flags gives the same runs). Prints the table condition /
success / crashes / failure reasons, with the nominal campaign (no perturbation) of the
same seed measured in the same session as the reference. Never gates anything: the
target (>= 95 % success, 0 crashes per condition) is for a person to read off.

``--before LIB`` runs the same campaigns a second time on another build of the firmware
host library (e.g. a copy of build/host/libah_fw.so from an older commit) in a child
process, and prints both columns.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

__all__ = ["CONDITIONS", "run", "main"]

BIAS_STEP_AT_S = 19.5   # mid-carry of the nominal mission (carry ~16.9 s to ~22.8 s)

# condition -> Perturbations fields: each perturbation alone at the strength the stack must hold
CONDITIONS: dict[str, dict[str, Any]] = {
    "nominal": {},
    "gusts 3 m/s + turbulence 1 m/s + gust 3 m/s": {"wind": (3.0, 1.0, 3.0)},
    "gyro-bias step 0.05 rad/s mid-carry": {"gyro_bias_step": (0.05, BIAS_STEP_AT_S)},
    "camera latency 200 ms, stamped": {"camera_latency": 0.2},
    "camera 5 Hz, 10 % flips": {"camera_hz": 5.0, "camera_flips": 0.10},
    "pallet 0.3 m off, camera in the loop": {"pallet_offset": 0.3},
}
HALF = "all of them at half strength"


def conditions() -> dict[str, dict[str, Any]]:
    from ..sim.perturb import Perturbations

    out = dict(CONDITIONS)
    every: dict[str, Any] = {}
    for name, p in CONDITIONS.items():
        every.update(p)
    out[HALF] = Perturbations.from_dict(every).scaled(0.5).to_dict()
    return out


def run(runs: int, seed: int, workers: int, only: list[str] | None = None, progress: bool = True) -> list[dict]:
    from ..sim.perturb import Perturbations
    from .engine import run_campaign
    from .spec import CampaignSpec

    rows = []
    with tempfile.TemporaryDirectory(prefix="aerohook-bench-robust-") as tmp:
        for k, (name, pert) in enumerate(conditions().items()):
            if only and not any(o in name for o in only):
                continue
            spec = CampaignSpec("pick_and_place", runs=runs, seed=seed, sitl=True,
                                perturb=Perturbations.from_dict(pert).to_dict())
            t0 = time.perf_counter()
            s = run_campaign(spec, Path(tmp) / f"c{k}", workers=workers, progress=progress, plot=False)
            rows.append({"condition": name, "perturbations": spec.perturb, "runs": s["runs"],
                         "successes": s["successes"], "success_rate": s["success_rate"], "crashes": s["crashes"],
                         "failure_reasons": s["failure_reasons"], "wall_s": time.perf_counter() - t0})
    return rows


def _table(after: list[dict], before: list[dict] | None) -> str:
    b = {r["condition"]: r for r in before or []}
    head = f"{'condition':46s} " + (f"{'before':>14s} " if before else "") + f"{'success':>14s} {'crashes':>7s}  reasons"
    lines = [head]
    for r in after:
        cell = lambda x: f"{x['successes']}/{x['runs']} ({x['success_rate'] * 100:3.0f} %)"
        prev = b.get(r["condition"])
        before_cell = (f"{cell(prev)} c{prev['crashes']}" if prev else "-") if before else None
        reasons = "; ".join(f"{k} x{v}" for k, v in r["failure_reasons"].items()) or "-"
        lines.append(f"{r['condition']:46s} " + (f"{before_cell:>14s} " if before else "") +
                     f"{cell(r):>14s} {r['crashes']:7d}  {reasons}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="aerohook bench robust", description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20, help="runs per condition (default 20)")
    ap.add_argument("--seed", type=int, default=19, help="campaign seed (default 19)")
    ap.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    ap.add_argument("--only", action="append", help="conditions whose name contains this (repeatable)")
    ap.add_argument("--before", type=Path, metavar="LIB", help="also run on this firmware host library build")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    a = ap.parse_args(argv)
    if a.runs < 1 or a.workers < 1:
        print("aerohook bench robust: --runs and --workers must be >= 1", file=sys.stderr)
        return 2
    if a.before is not None and not a.before.is_file():
        print(f"aerohook bench robust: --before {a.before}: no such library", file=sys.stderr)
        return 2
    before = None
    if a.before is not None:
        cmd = [sys.executable, "-m", "aerohook.campaign.perturb_bench", "--runs", str(a.runs), "--seed", str(a.seed),
               "--workers", str(a.workers), "--json"] + sum((["--only", o] for o in a.only or []), [])
        env = {**os.environ, "AEROHOOK_FWLIB": str(a.before.resolve())}
        out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout
        before = json.loads(out)
    after = run(a.runs, a.seed, a.workers, a.only, progress=not a.json)
    if a.json:
        print(json.dumps(after, indent=2))
        return 0
    print(f"firmware-in-the-loop pick-and-place, {a.runs} runs per condition, seed {a.seed}")
    print(_table(after, before))
    return 0


if __name__ == "__main__":
    sys.exit(main())
