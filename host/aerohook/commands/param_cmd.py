"""``aerohook param list|get|set|save``: the vehicle's parameters over MAVLink."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _link_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--link", default="udpout:127.0.0.1:14560",
                   help="pymavlink URL or serial port of the vehicle (default udpout:127.0.0.1:14560, SITL)")
    p.add_argument("--baud", type=int, default=57600, help="serial baud rate")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the vehicle")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("param", help="list, get, set or save the vehicle's parameters")
    ps = p.add_subparsers(dest="param_cmd", metavar="ACTION", required=True)
    a = ps.add_parser("list", help="print every parameter")
    _link_args(a)
    a = ps.add_parser("get", help="print one parameter")
    a.add_argument("name")
    _link_args(a)
    a = ps.add_parser("set", help="set one parameter (refused when out of range)")
    a.add_argument("name")
    a.add_argument("value", type=float)
    _link_args(a)
    a = ps.add_parser("save", help="write every parameter to a JSON file")
    a.add_argument("file", type=Path)
    _link_args(a)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..gcs.client import LinkTimeout, VehicleClient
    from ..mavlink_dialect import connect

    conn = connect(args.link, baud=args.baud, source_system=255, source_component=190)
    try:
        cl = VehicleClient(conn, timeout_s=args.timeout)
        cl.wait_heartbeat()
        if args.param_cmd == "list":
            for name, (value, _) in sorted(cl.fetch_all().items()):
                print(f"{name:16s} {value}")
        elif args.param_cmd == "get":
            print(f"{args.name} {cl.get(args.name)}")
        elif args.param_cmd == "set":
            try:
                print(f"{args.name} {cl.set(args.name, args.value)}")
            except ValueError as exc:
                print(f"aerohook param: {exc}", file=sys.stderr)
                return 1
        elif args.param_cmd == "save":
            values = {k: v for k, (v, _) in sorted(cl.fetch_all().items())}
            args.file.write_text(json.dumps(values, indent=2))
            print(f"{len(values)} parameters -> {args.file}")
    except LinkTimeout as exc:
        print(f"aerohook param: {exc}", file=sys.stderr)
        return 2
    finally:
        conn.close()
    return 0
