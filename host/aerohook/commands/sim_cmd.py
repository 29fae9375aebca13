"""``aerohook sim``: fly the firmware's host build (SITL).

At this stage the SITL binary integrates the attitude from a constant body rate
with shared_c and checks it against the closed form; the lockstep plant, tlog and
summary of the full SITL (issue 7) replace this as they land.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import time
from pathlib import Path


def find_sitl() -> Path:
    env = os.environ.get("AEROHOOK_SITL")
    candidates = [Path(env)] if env else []
    here = Path(__file__).resolve()
    candidates += [p / "build" / "sitl" / "aerohook_sitl" for p in [Path.cwd(), *here.parents]]
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    raise FileNotFoundError("the SITL firmware build was not found: run `make sitl` in the aerohook checkout "
                            "(or point AEROHOOK_SITL at the binary)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sim", help="fly the firmware in simulation (SITL)")
    p.add_argument("--duration", type=float, default=10.0, help="simulated seconds (default 10)")
    p.add_argument("--out", type=Path, default=Path("out/sim"), help="output folder (summary.json)")
    p.add_argument("--no-gui", action="store_true", help="no plot window")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if not args.duration > 0:
        raise SystemExit("aerohook sim: --duration must be > 0 seconds")
    sitl = find_sitl()
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    # headless and flat out; no telemetry port (the full plant-in-the-loop run is issue 7)
    proc = subprocess.run([str(sitl), "--duration", repr(args.duration), "--speed", "0"], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    print(proc.stdout, end="")
    summary = {"duration_s": args.duration, "wall_s": wall, "realtime_factor": args.duration / wall if wall else None,
               "firmware_exit_code": proc.returncode, "firmware_output": proc.stdout.strip().splitlines()}
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"aerohook sim: {args.duration:g} s simulated in {wall:.3f} s wall; summary in {args.out / 'summary.json'}")
    return proc.returncode
