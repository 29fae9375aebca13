"""``aerohook bench dynamics``: median ns per call of the dynamics (C loops and Python wrappers)."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="benchmarks: `aerohook bench dynamics` (ABA, RNEA, Euler-Lagrange, plant step)")
    p.add_argument("what", choices=["dynamics"], help="which benchmark")
    p.add_argument("--reps", type=int, default=15, help="batches; the median is reported")
    p.add_argument("--calls", type=int, default=2000, help="calls per batch (C loops; Python uses a quarter)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import bench

    return bench.main(["--reps", str(args.reps), "--calls", str(args.calls)])
