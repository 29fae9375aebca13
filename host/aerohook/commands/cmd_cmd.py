"""``aerohook cmd arm|disarm``: commands to the vehicle, each confirmed by COMMAND_ACK."""
from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("cmd", help="send a command to the vehicle (arm, disarm)")
    p.add_argument("action", choices=["arm", "disarm"])
    p.add_argument("--force", action="store_true", help="skip the pre-arm checks (MAVLink magic 21196)")
    p.add_argument("--link", default="udpout:127.0.0.1:14560", help="pymavlink URL or serial port")
    p.add_argument("--baud", type=int, default=57600)
    p.add_argument("--timeout", type=float, default=5.0)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..gcs.client import LinkTimeout, VehicleClient
    from ..mavlink_dialect import connect

    conn = connect(args.link, baud=args.baud, source_system=255, source_component=190)
    try:
        cl = VehicleClient(conn, timeout_s=args.timeout)
        cl.wait_heartbeat()
        result = cl.arm(args.action == "arm", force=args.force)
    except LinkTimeout as exc:
        print(f"aerohook cmd: {exc}", file=sys.stderr)
        return 2
    finally:
        conn.close()
    names = {0: "ACCEPTED", 1: "TEMPORARILY_REJECTED", 2: "DENIED", 3: "UNSUPPORTED", 4: "FAILED", 5: "IN_PROGRESS"}
    print(f"{args.action}: {names.get(result, result)}")
    return 0 if result == 0 else 1
