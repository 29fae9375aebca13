"""``aerohook param list|get|set|save|push``: the vehicle's parameters over MAVLink.

``push FILE`` sends a vehicle overlay (``aerohook identify/calibrate --write-vehicle``)
or a JSON file of ``{name: value}`` (``param save``): each value is set and read back."""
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
    a = ps.add_parser("push", help="set every parameter of a vehicle overlay TOML (or a saved JSON file)")
    a.add_argument("file", type=Path)
    a.add_argument("--json", action="store_true", help="print one JSON object (set, refused, host_only)")
    _link_args(a)
    a = ps.add_parser("save", help="write every parameter to a JSON file")
    a.add_argument("file", type=Path)
    _link_args(a)
    p.set_defaults(func=run)


def _push_values(path: Path) -> tuple[dict[str, float], list[str]]:
    """(parameters to set, overlay entries that stay on the host) of FILE; ValueError when unreadable."""
    from ..identify import InputError, vehicle_overlay

    if path.suffix.lower() == ".json":
        try:
            d = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ValueError(f"{path}: not a readable JSON file ({exc})") from None
        if not isinstance(d, dict) or not all(isinstance(v, (int, float)) for v in d.values()):
            raise ValueError(f"{path}: expected a JSON object of name: number")
        return {str(k): float(v) for k, v in d.items()}, []
    try:
        return vehicle_overlay.to_params(vehicle_overlay.read(path))
    except InputError as exc:
        raise ValueError(str(exc)) from None


def _push(cl, args: argparse.Namespace) -> int:
    values, host_only = args.push_values
    done: dict[str, float] = {}
    refused: dict[str, str] = {}
    known = cl.fetch_all()
    for name, value in values.items():
        if name not in known:
            refused[name] = "not a parameter of this vehicle (older firmware?)"
            continue
        try:
            done[name] = float(cl.set(name, value))
        except ValueError as exc:
            refused[name] = str(exc)
    if args.json:
        print(json.dumps({"set": done, "refused": refused, "host_only": host_only}))
    else:
        for name, value in done.items():
            print(f"{name:16s} {value:.7g}")
        for name, why in refused.items():
            print(f"aerohook param push: {name}: {why}", file=sys.stderr)
        if host_only:
            print(f"kept on the host (no vehicle parameter): {', '.join(host_only)}")
        print(f"{len(done)} of {len(values)} parameters set from {args.file}")
    return 1 if refused else 0


def run(args: argparse.Namespace) -> int:
    from ..gcs.client import LinkTimeout, VehicleClient
    from ..mavlink.dialect import connect

    if args.param_cmd == "push":  # read the file before touching the link: bad input changes nothing
        try:
            args.push_values = _push_values(args.file)
        except (OSError, ValueError) as exc:
            print(f"aerohook param push: {exc}", file=sys.stderr)
            return 2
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
        elif args.param_cmd == "push":
            return _push(cl, args)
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
