"""``aerohook cmd ACTION``: commands to the vehicle, each confirmed by COMMAND_ACK.

  aerohook cmd arm [--force]            arm (pre-arm checks unless --force)
  aerohook cmd disarm [--force]         disarm (refused in the air unless --force)
  aerohook cmd mode hold|land|offboard|manual
  aerohook cmd joints T1 T2             joint targets [deg]
  aerohook cmd goto X Y Z [--yaw DEG]   position setpoint in ENU [m] (switch to offboard first)
  aerohook cmd esc-cal                  ESC end-point calibration (PROPS OFF, battery disconnected):
                                        the maximum pulse for 10 s while you connect the battery and
                                        the ESCs beep, then the minimum for 4 s; disarmed only
"""
from __future__ import annotations

import argparse
import math
import sys

_RESULTS = {0: "ACCEPTED", 1: "TEMPORARILY_REJECTED", 2: "DENIED", 3: "UNSUPPORTED", 4: "FAILED", 5: "IN_PROGRESS"}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("cmd", help="send a command to the vehicle (arm, disarm, mode, joints, goto, esc-cal)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("action", choices=["arm", "disarm", "mode", "joints", "goto", "esc-cal"])
    p.add_argument("values", nargs="*", help="mode name, joint angles [deg] or x y z [m]")
    p.add_argument("--yaw", type=float, default=0.0, help="goto: heading in ENU [deg] (0 = east)")
    p.add_argument("--force", action="store_true", help="arm/disarm without the checks (MAVLink magic 21196)")
    p.add_argument("--link", default="udpout:127.0.0.1:14560", help="pymavlink URL or serial port")
    p.add_argument("--baud", type=int, default=57600)
    p.add_argument("--timeout", type=float, default=5.0)
    p.set_defaults(func=run)


def _need(args: argparse.Namespace, n: int, what: str) -> list[float]:
    if len(args.values) != n:
        raise SystemExit(f"aerohook cmd {args.action}: needs {what}")
    try:
        vals = [float(v) for v in args.values]
    except ValueError:
        raise SystemExit(f"aerohook cmd {args.action}: {what} must be numbers") from None
    if not all(math.isfinite(v) for v in vals):
        raise SystemExit(f"aerohook cmd {args.action}: {what} must be finite")
    return vals


def run(args: argparse.Namespace) -> int:
    from ..gcs.client import LinkTimeout, VehicleClient, send_position_setpoint, set_joint_targets, set_mode
    from ..mavlink.dialect import connect

    if args.action == "mode" and len(args.values) != 1:
        raise SystemExit("aerohook cmd mode: needs one of manual, hold, land, offboard")
    vals = _need(args, 2, "two joint angles in degrees") if args.action == "joints" else (
        _need(args, 3, "x y z in metres (ENU)") if args.action == "goto" else [])
    conn = connect(args.link, baud=args.baud, source_system=255, source_component=190)
    try:
        cl = VehicleClient(conn, timeout_s=args.timeout)
        cl.wait_heartbeat()
        if args.action in ("arm", "disarm"):
            result = cl.arm(args.action == "arm", force=args.force)
        elif args.action == "mode":
            try:
                result = set_mode(cl, args.values[0])
            except ValueError as exc:
                raise SystemExit(f"aerohook cmd mode: {exc}") from None
        elif args.action == "joints":
            result = set_joint_targets(cl, math.radians(vals[0]), math.radians(vals[1]))
        elif args.action == "esc-cal":
            # MAV_CMD_PREFLIGHT_CALIBRATION param7 = 1: ESC calibration (common.xml)
            result = cl.command(cl.d.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 0, 0, 1.0)
            if result == 0:
                print("esc-cal: PROPS OFF. The ESCs get the maximum pulse now: connect the battery, wait for the "
                      "beeps; after 10 s the minimum pulse follows for 4 s (a second beep sequence), then normal "
                      "output. Disconnect the battery afterwards.")
        else:
            send_position_setpoint(cl, vals, math.radians(args.yaw))
            print(f"goto: setpoint ({vals[0]:g}, {vals[1]:g}, {vals[2]:g}) m ENU sent (no ACK in MAVLink for "
                  "setpoints; the vehicle follows it in offboard mode)")
            return 0
    except LinkTimeout as exc:
        print(f"aerohook cmd: {exc}", file=sys.stderr)
        return 2
    finally:
        conn.close()
    print(f"{args.action}: {_RESULTS.get(result, result)}")
    return 0 if result == 0 else 1
