"""``aerohook report flight.tlog --out report.html``: one self-contained HTML page
(no network) with interactive plots of attitude, position and targets, joints,
motors, estimator health and link quality on a shared time axis, and the events
(STATUSTEXT, failsafes, mode changes, arming), like PX4's Flight Review."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="flight report page (HTML) from a .tlog", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("tlog", type=Path, help="the flight's .tlog")
    p.add_argument("--out", type=Path, default=None, help="the HTML page to write (default: next to the tlog)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if not args.tlog.is_file():
        print(f"aerohook report: {args.tlog}: no such file", file=sys.stderr)
        return 2
    from ..gcs.report import extract, render

    try:
        data = extract(args.tlog)
    except (ValueError, OSError) as e:
        print(f"aerohook report: {e}", file=sys.stderr)
        return 2
    out = args.out or args.tlog.with_suffix(".html")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(render(data), encoding="utf-8")
    tmp.replace(out)  # never a half-written page
    print(f"aerohook report: {out} ({len(data['panels'])} panels, {data['messages']} messages, "
          f"{data['duration_s']:.1f} s, {len(data['events'])} events)")
    return 0
