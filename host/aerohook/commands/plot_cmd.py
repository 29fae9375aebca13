"""``aerohook plot LOG --out DIR``: PNG figures of any .tlog."""
from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="render PNG figures (attitude, position, velocity, joints, motors, estimator) "
                                    "from a .tlog")
    p.add_argument("log", type=Path, help="a .tlog file (aerohook, QGroundControl or MAVProxy)")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: next to the log)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..plots import render

    if not args.log.is_file():
        raise SystemExit(f"aerohook plot: no such log file: {args.log}")
    out = args.out or args.log.with_suffix("")
    files = render(args.log, out)
    if not files:
        print(f"aerohook plot: {args.log} holds no plottable messages")
        return 1
    for f in files:
        print(f)
    return 0
