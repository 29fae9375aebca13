"""``aerohook servo``: bring-up of the arm's Dynamixel XH430s.

  aerohook servo scan  --port /dev/ttyUSB0              # every standard rate, 9,600 .. 4.5 M
  aerohook servo setup --port /dev/ttyUSB0 --id 2       # the one connected servo -> ID 2, bus rate

Servos ship with ID 1 at 57,600 bps; the firmware talks to IDs 1 and 2 at 4 Mbps.
Connect ONE servo at a time (two servos with the same ID answer over one another),
run `setup --id 1` for the joint-1 servo and `setup --id 2` for the joint-2 servo.
`--port` is a U2D2 / USB-RS485 adapter, or with `--via-teensy` the Teensy's USB port:
the flight controller then bridges to its Dynamixel bus (MAVLink SERIAL_CONTROL,
disarmed only, ESCs held at minimum).

Exit status: 0 done, 1 no servo answered / a write or read-back failed, 2 bad input
(port missing, refused set-up)."""
from __future__ import annotations

import argparse
import json
import sys


def _bauds(text: str) -> list[int]:
    from ..servo.client import CODE_BY_BAUD

    out = []
    for part in text.split(","):
        try:
            b = int(float(part.strip()))
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a baud rate: {part!r}") from None
        if b not in CODE_BY_BAUD:
            raise argparse.ArgumentTypeError(f"{b} is not a Dynamixel rate (one of {sorted(CODE_BY_BAUD)})")
        out.append(b)
    return out


def _max_id(text: str) -> int:
    v = int(text)
    if not 0 <= v <= 252:
        raise argparse.ArgumentTypeError("must be 0..252")
    return v


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("servo", help="find and set up the arm's Dynamixel XH430 servos (ID, baud rate)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ss = p.add_subparsers(dest="servo_command", metavar="ACTION")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--port", required=True, help="serial port of the adapter (or the Teensy with --via-teensy)")
    common.add_argument("--via-teensy", action="store_true",
                        help="the port is the Teensy's USB: reach its Dynamixel bus through MAVLink SERIAL_CONTROL")
    common.add_argument("--bauds", type=_bauds, default=None,
                        help="comma-separated rates to scan (default: all eight, 57600 first)")
    common.add_argument("--max-id", type=_max_id, default=252,
                        help="highest ID the broadcast PING waits for (default 252; less is faster)")
    common.add_argument("--json", action="store_true", help="machine-readable output")
    sp = ss.add_parser("scan", parents=[common], help="which servos answer at which rate")
    sp.set_defaults(func=run_scan)
    st = ss.add_parser("setup", parents=[common], help="give the one connected servo an ID and the bus rate")
    st.add_argument("--id", type=_max_id, required=True, help="the ID it gets (1 = joint 1, 2 = joint 2)")
    st.add_argument("--baud", type=int, default=None, help="the rate it gets (default: the firmware's bus rate)")
    st.add_argument("--from-id", type=_max_id, default=None, help="pick the servo by its present ID")
    st.add_argument("--from-baud", type=int, default=None, help="pick the servo by its present rate")
    st.set_defaults(func=run_setup)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])


def _err(msg: str) -> None:
    print(f"aerohook servo: {msg}", file=sys.stderr)


def _open(args: argparse.Namespace):
    from ..servo.client import DxlClient

    if args.via_teensy:
        from ..servo.passthrough import MavSerialTransport

        t = MavSerialTransport(args.port)
        return DxlClient(t, margin_s=0.15), t
    from ..servo.transport import SerialTransport

    t = SerialTransport(args.port)
    return DxlClient(t), t


def _scan(client, args: argparse.Namespace):
    from ..servo.client import SCAN_ORDER
    from ..servo.scan import scan

    bauds = args.bauds or list(SCAN_ORDER)
    bar = None
    if not args.json and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=len(bauds), desc="scanning", unit="rate", file=sys.stderr, leave=False)
    try:
        return scan(client, bauds, args.max_id, progress=(lambda b: bar.update(1)) if bar else None), bauds
    finally:
        if bar is not None:
            bar.close()


def _session(args: argparse.Namespace, job):
    """Opens the port, runs job(client) and closes it; (exit status, result): transport
    trouble and refusals are one line on stderr and status 2, a failed set-up 1."""
    from ..servo.bringup import SetupFailed, SetupRefused
    from ..servo.transport import TransportError

    try:
        client, t = _open(args)
    except TransportError as exc:
        _err(str(exc))
        return 2, None
    try:
        return 0, job(client)
    except TransportError as exc:
        _err(str(exc))
        return 2, None
    except SetupRefused as exc:
        _err(f"{exc} (nothing written)")
        return 2, None
    except SetupFailed as exc:
        _err(str(exc))
        return 1, None
    finally:
        t.close()


def _print(args: argparse.Namespace, doc: dict, lines: list[str]) -> None:
    print(json.dumps(doc, indent=1) if args.json else "\n".join(lines))


def run_scan(args: argparse.Namespace) -> int:
    rc, out = _session(args, lambda client: _scan(client, args))
    if rc:
        return rc
    res, bauds = out
    n_ok = sum(1 for f in res.found if not f.collision)
    _print(args, res.to_json(), [f.describe() for f in res.found] + [
        f"{n_ok} servo(s), {len(res.found) - n_ok} collision(s); {len(bauds)} rates in "
        f"{sum(res.seconds_per_baud.values()):.1f} s"])
    if not res.found:
        _err(f"no servo answered at {', '.join(str(b) for b in bauds)} bps: check power (12 V) and the A/B wiring")
        return 1
    return 0


def run_setup(args: argparse.Namespace) -> int:
    from ..servo.bringup import choose, firmware_settings, setup_servo
    from ..servo.client import CODE_BY_BAUD

    ids, fw_baud = firmware_settings()
    new_baud = fw_baud if args.baud is None else args.baud
    for what, b in (("--baud", new_baud), ("--from-baud", args.from_baud)):
        if b is not None and b not in CODE_BY_BAUD:
            _err(f"{what} must be one of {sorted(CODE_BY_BAUD)}, got {b}")
            return 2
    args.bauds = args.bauds or ([args.from_baud] if args.from_baud else None)

    def job(client):
        res, _ = _scan(client, args)
        f = choose(res, args.from_id, args.from_baud, args.id, new_baud)
        return f, setup_servo(client, f, args.id, new_baud)

    rc, out = _session(args, job)
    if rc:
        return rc
    f, rep = out
    lines = [f"servo ID {f.dxl_id} at {f.baud} bps -> ID {rep.dxl_id} at {rep.baud} bps: " + ", ".join(rep.steps)]
    if rep.dxl_id not in ids or rep.baud != fw_baud:
        lines.append(f"note: the firmware uses IDs {', '.join(map(str, ids))} at {fw_baud} bps")
    _print(args, rep.to_json(), lines)
    return 0
