"""``aerohook estimate LOG``: replay a recorded flight (tlog) through the estimator.

IMU samples (HIGHRES_IMU) drive the time update; VISION_POSITION_ESTIMATE (the
camera's body pose), AH_JOINT_STATE (the Dynamixel encoders, project dialect; the
replay works without them), SCALED_PRESSURE (barometer) and the magnetometer
fields of HIGHRES_IMU correct it. NED/FRD messages are converted to ENU/FLU here,
at the boundary. The result is plotted, estimate against measurement, to a PNG
(matplotlib, Agg) and summarized as JSON on stdout.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("estimate", help="replay a tlog through the state estimator and plot it")
    p.add_argument("log", help="tlog with HIGHRES_IMU and VISION_POSITION_ESTIMATE (+ AH_JOINT_STATE)")
    p.add_argument("--out", help="PNG to write (default: LOG with suffix _estimate.png)")
    p.add_argument("--no-gating", action="store_true", help="turn the chi-square gates off (the thesis's filter)")
    p.add_argument("--no-baro", action="store_true", help="ignore SCALED_PRESSURE")
    p.add_argument("--no-mag", action="store_true", help="ignore the magnetometer")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..estimator_replay import plot, replay

    log = Path(args.log)
    if not log.is_file():
        print(f"aerohook estimate: {log}: no such file")
        return 2
    try:
        res = replay(log, gating=not args.no_gating, use_baro=not args.no_baro, use_mag=not args.no_mag)
    except ValueError as exc:
        print(f"aerohook estimate: {exc}")
        return 1
    out = Path(args.out) if args.out else log.with_name(log.stem + "_estimate.png")
    plot(res, out)
    print(json.dumps({"plot": str(out), "messages": res["counts"], "stats": res["stats"], "faults": res["faults"],
                      "final": res["final"]}, indent=2))
    return 0
