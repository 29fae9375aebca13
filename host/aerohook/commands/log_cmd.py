"""``aerohook log URL --out FILE``: record MAVLink to a .tlog without the dashboard.

Meant for the Raspberry Pi on the vehicle (USB at full rate) or a headless ground
machine. Any pyserial / pymavlink URL works (/dev/ttyACM0, udpin:0.0.0.0:14550,
tcp:host:port). Every message is written and flushed as it arrives; when the link
drops, the logger reconnects on its own and the gap stays visible in the log."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("log", help="record MAVLink from a link into a .tlog (no dashboard)")
    p.add_argument("url", help="serial port or pymavlink URL, e.g. /dev/ttyACM0 or udpin:0.0.0.0:14550")
    p.add_argument("--out", type=Path, required=True, help="the .tlog to append to")
    p.add_argument("--baud", type=int, default=115200, help="serial baud rate (default 115200)")
    p.add_argument("--duration", type=float, default=0.0, help="stop after S seconds (0: run until Ctrl-C)")
    p.add_argument("--quiet", action="store_true", help="no periodic status line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..mavlink.dialect import connect
    from ..mavlink.tlog import TlogWriter

    stop_at = time.monotonic() + args.duration if args.duration > 0 else None
    last_status = time.monotonic()
    with TlogWriter(args.out) as log:
        conn = None
        while stop_at is None or time.monotonic() < stop_at:
            if conn is None:
                try:
                    conn = connect(args.url, baud=args.baud, robust_parsing=True)
                except (OSError, ValueError) as exc:
                    print(f"aerohook log: cannot open {args.url}: {exc}; retrying in 1 s", file=sys.stderr)
                    time.sleep(1.0)
                    continue
            try:
                msg = conn.recv_match(blocking=True, timeout=0.2)
            except (OSError, ValueError) as exc:  # serial unplugged, socket error
                print(f"aerohook log: link lost ({exc}); reconnecting", file=sys.stderr)
                conn.close()
                conn = None
                continue
            if msg is not None and msg.get_type() != "BAD_DATA":
                log.write(msg.get_msgbuf())
            if not args.quiet and time.monotonic() - last_status > 5.0:
                print(f"aerohook log: {log.records} messages, {log.bytes} bytes -> {args.out}", flush=True)
                last_status = time.monotonic()
        if conn is not None:
            conn.close()
        print(f"aerohook log: {log.records} messages, {log.bytes} bytes -> {args.out}")
    return 0
