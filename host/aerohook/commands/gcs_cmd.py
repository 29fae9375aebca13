"""``aerohook gcs``: live terminal dashboard of the vehicle, logging to a .tlog.

Examples:
  aerohook gcs --port /dev/ttyUSB0 --baud 9600      (the APC220 radio)
  aerohook gcs udpin:0.0.0.0:14550                   (SITL)
  aerohook gcs --port /dev/ttyUSB0 --serve udpin:14551 --serve tcpin:5760
                        (and serve the link to QGroundControl, MAVProxy, MAVSDK ... at once)
It reconnects on its own when the radio drops out; the gap stays visible in the log.
--serve ENDPOINT (repeatable; udpout:HOST:PORT, udpin:[HOST:]PORT, tcpin:[HOST:]PORT,
127.0.0.1 unless a host is given) routes the link to any number of ground stations
(aerohook.gcs.router): each gets the vehicle's telemetry and can command it; answers
addressed to one station go to that station only.
"""
from __future__ import annotations

import argparse
import sys
import time
from datetime import datetime
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("gcs", help="live telemetry dashboard (and .tlog logging) over radio, USB or UDP",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("url", nargs="?", help="pymavlink URL (udpin:..., tcp:..., a serial device); or use --port")
    p.add_argument("--port", help="serial port of the radio or USB link, e.g. /dev/ttyUSB0")
    p.add_argument("--baud", type=int, default=9600, help="serial baud rate (APC220 default 9600)")
    p.add_argument("--log", type=Path, default=None, help="the .tlog to write (default out/gcs-<time>.tlog)")
    p.add_argument("--no-log", action="store_true", help="do not write a .tlog")
    p.add_argument("--duration", type=float, default=0.0, help="stop after S seconds (0: until Ctrl-C)")
    p.add_argument("--refresh", type=float, default=4.0, help="dashboard refreshes per second")
    p.add_argument("--plot", action="store_true", help="open a live plot window (needs a display)")
    p.add_argument("--plot-png", type=Path, default=None, help="keep a live plot PNG up to date (headless)")
    p.add_argument("--serve", metavar="ENDPOINT", action="append", default=[],
                   help="serve the link to more ground stations: udpout:HOST:PORT, udpin:[HOST:]PORT, "
                        "tcpin:[HOST:]PORT; repeatable; HOST defaults to 127.0.0.1")
    p.set_defaults(func=run)


def _router(specs: list[str]):
    if not specs:
        return None
    from ..gcs.router import Router, parse_endpoint

    try:
        return Router([parse_endpoint(s) for s in specs])
    except (ValueError, OSError) as e:
        print(f"aerohook gcs: --serve {e}", file=sys.stderr)
        raise SystemExit(2)  # a user error: nothing was opened or written


def run(args: argparse.Namespace) -> int:
    from ..gcs.dashboard import render
    from ..gcs.session import GcsSession

    url = args.url or args.port
    if not url:
        raise SystemExit("aerohook gcs: give a link, e.g. `aerohook gcs --port /dev/ttyUSB0 --baud 9600` "
                         "or `aerohook gcs udpin:0.0.0.0:14550`")
    router = _router(args.serve)
    log = None if args.no_log else (args.log or Path("out") / f"gcs-{datetime.now():%Y%m%d-%H%M%S}.tlog")
    plot = None
    if args.plot or args.plot_png:
        from ..gcs.liveplot import LivePlot

        try:
            plot = LivePlot(window=args.plot, png=args.plot_png)
        except RuntimeError as exc:
            raise SystemExit(f"aerohook gcs: {exc}") from None
    session = GcsSession(url, baud=args.baud, log_path=log)
    if router is not None:
        session.forward = router.send
    tty = sys.stdout.isatty()
    stop_at = time.monotonic() + args.duration if args.duration > 0 else None
    next_draw = 0.0
    try:
        while stop_at is None or time.monotonic() < stop_at:
            session.poll(timeout=0.05 if router is None else 0.01)
            if router is not None:
                for frame in router.poll():
                    session.write(frame)
            now = time.monotonic()
            if now >= next_draw:
                text = render(session.telemetry, now, title=f"aerohook gcs {url}")
                if session.last_error and not session.telemetry.connected(now):
                    text += f"\n! {session.last_error}"
                if router is not None:
                    text += f"\nserving {router.clients()} ground station(s) on {', '.join(args.serve)}"
                if log is not None:
                    text += f"\nlogging to {log} ({session.log.records if session.log else 0} messages)"
                sys.stdout.write(("\x1b[H\x1b[2J" if tty else "\n") + text + "\n")
                sys.stdout.flush()
                if plot is not None:
                    plot.sample(session.telemetry, now)
                    plot.draw()
                next_draw = now + 1.0 / max(args.refresh, 0.1)
    except KeyboardInterrupt:
        pass
    finally:
        session.close()
        if router is not None:
            router.close()
        if plot is not None:
            plot.close()
    return 0
