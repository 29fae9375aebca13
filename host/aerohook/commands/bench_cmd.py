"""``aerohook bench dynamics``: median ns per call of the dynamics (C loops and Python wrappers).
``aerohook bench sitl``: simulated seconds per wall second of the lockstep SITL at 1 kHz
(median of --runs flights of --duration s) and the per-step cost breakdown.
``aerohook bench robust``: pick-and-place success / crashes per perturbation (aerohook.campaign.perturb_bench).
``aerohook bench vision``: marker detection fps at 2328x1748 and 1164x874, raw ArucoDetector vs. the
whole vision pipeline vs. region-of-interest tracking (aerohook.vision.bench)."""
from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="benchmarks: `aerohook bench dynamics` (ABA, RNEA, Euler-Lagrange, plant step), "
                                     "`aerohook bench sitl` (lockstep SITL speed and per-step breakdown), "
                                     "`aerohook bench vision` (marker detection fps, pipeline overhead, tracking)")
    p.add_argument("what", choices=["dynamics", "sitl", "vision", "bindings", "campaign", "robust"],
                   help="which benchmark (bindings: aerohook.dynamics against pinocchio per call, and the batch API; "
                        "campaign: runs per second on 1 and 2 local workers and a 2-worker Dask LocalCluster; "
                        "robust: the firmware-in-the-loop pick-and-place per perturbation, "
                        "`python -m aerohook.campaign.perturb_bench --help` for its options)")
    p.add_argument("--reps", type=int, default=15, help="batches; the median is reported")
    p.add_argument("--calls", type=int, default=2000, help="calls per batch (C loops; Python uses a quarter)")
    p.add_argument("--duration", type=float, default=10.0, help="sitl: simulated seconds per run")
    p.add_argument("--runs", type=int, default=None,
                   help="sitl: timed runs, each paired with a bare-plant run (default and least 5; the medians are "
                        "reported); robust: runs per condition (20); campaign: runs per engine (8)")
    p.add_argument("--seed", type=int, default=0, help="sitl: seed of the runs")
    p.add_argument("--no-breakdown", action="store_true", help="sitl: skip the instrumented breakdown run")
    p.add_argument("--frames", type=int, default=40, help="vision: rendered frames per resolution")
    p.add_argument("--json", action="store_true", help="sitl, vision: print the figures as JSON")
    p.add_argument("--threads", type=int, default=1, help="vision: OpenCV threads (1: one core, timed by CPU time)")
    p.add_argument("--workers", type=int, default=1, help="robust: local worker processes")
    p.add_argument("--only", action="append", help="robust: conditions whose name contains this (repeatable)")
    p.add_argument("--scenario", default="hover", choices=["hover", "pick_and_place"], help="campaign: the scenario")
    p.add_argument("--sitl", action="store_true", help="campaign: firmware in the loop")
    p.add_argument("--perturb", metavar="JSON|half",
                   help="campaign: a perturbed firmware-in-the-loop pick-and-place (JSON of the perturbation fields, "
                        "or half: all of them at half strength)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.what == "sitl":
        return _sitl(args)
    if args.what == "vision":
        return _vision(args)
    if args.what == "bindings":
        from ..bench import bindings as bench_bindings
        return bench_bindings.main(["--reps", str(args.reps), "--calls", str(max(1, args.calls // 4))])
    if args.what == "robust":
        from ..campaign import perturb_bench
        return perturb_bench.main(["--runs", str(args.runs or 20), "--seed", str(args.seed or 19),
                                   "--workers", str(args.workers)] + sum((["--only", o] for o in args.only or []), []))
    if args.what == "campaign":
        from ..campaign import bench as campaign_bench
        extra = (["--sitl"] if args.sitl else []) + (["--perturb", args.perturb] if args.perturb else [])
        return campaign_bench.main(["--runs", str(args.runs or 8), "--seed", str(args.seed),
                                    "--scenario", args.scenario] + extra)
    from ..bench import dynamics as bench

    return bench.main(["--reps", str(args.reps), "--calls", str(args.calls)])


def _sitl(args: argparse.Namespace) -> int:
    from ..sim import sitl_bench

    runs = sitl_bench.MIN_RUNS if args.runs is None else args.runs
    if not args.duration > 0 or runs < sitl_bench.MIN_RUNS:
        print(f"aerohook bench sitl: --duration must be > 0 and --runs >= {sitl_bench.MIN_RUNS}", file=sys.stderr)
        return 2

    r = sitl_bench.run(args.duration, runs, args.seed, breakdown=not args.no_breakdown)
    if args.json:
        import json

        print(json.dumps(sitl_bench.as_json(r), indent=2))
    else:
        print(sitl_bench.format_result(r))
    return 0


def _vision(args: argparse.Namespace) -> int:
    if args.frames < 2 or args.reps < 1 or args.threads < 1:
        raise SystemExit("aerohook bench vision: --frames must be >= 2, --reps >= 1 and --threads >= 1")
    import json

    from ..vision import bench

    reps = 5 if args.reps == 15 else args.reps  # the shared default is dynamics' 15 batches; 5 passes here
    rows = bench.run(n_frames=args.frames, reps=reps, progress=not args.json, threads=args.threads)
    print(json.dumps(rows, indent=2) if args.json else bench.format_result(rows))
    return 0
