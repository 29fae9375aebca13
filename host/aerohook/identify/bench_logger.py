"""The thrust-stand logger behind ``aerohook identify rotor --live LINK``.

It steps the throttle of ONE ESC through a schedule with MAV_CMD_DO_MOTOR_TEST (the
vehicle disarmed; the firmware drives that motor only, until the command's timeout)
and records the stand's readings for each step: a scale / tachometer that prints
CSV lines on a serial port (or any pyserial URL), with a header line (or
``--columns``) naming its columns in the stand format (``rpm`` or ``omega_rad_s``,
``thrust_g`` / ``thrust_N`` / ``thrust_kgf``, optional ``torque_Nm``). Each step
waits ``--settle`` seconds for the rotor to reach its speed and averages the
readings of the next ``--dwell`` seconds into one row of the stand CSV (item 1's
format, written to ``--out``), which is then fitted as ``--csv`` would be.

The motor is stopped (throttle 0) after every step, on Ctrl-C, on any error and at
the end; the vehicle itself refuses arming while a motor test runs.
"""
from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

from . import InputError

__all__ = ["SAFETY", "add_args", "parse_schedule", "record"]

MAV_CMD_DO_MOTOR_TEST = 209
SAFETY = """\
SAFETY (--live): a rotor on a stand is a saw.
  * First run of a new set-up: PROPELLER OFF, check that the right motor turns, the
    right way, and that the schedule and the readings make sense.
  * With the propeller on: the stand clamped, nobody within reach or in the rotor
    plane, the battery disconnect within reach.
  * The vehicle must be DISARMED: the logger spins one motor through the vehicle's
    motor test (MAV_CMD_DO_MOTOR_TEST); the vehicle refuses to arm meanwhile, and
    every step ends with the motor stopped (also on Ctrl-C and on a link loss: the
    firmware stops it when the command's timeout runs out).
  * --yes confirms all of the above; without it the logger asks."""


def add_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("bench logger (--live)")
    g.add_argument("--motor", type=int, default=1, help="motor 1-4 on the stand (default 1)")
    g.add_argument("--schedule", default="10:90:10",
                   help="throttle steps [%%]: START:STOP:STEP or a list 10,20,35 (default 10:90:10)")
    g.add_argument("--repeats", type=int, default=1, help="passes through the schedule (default 1)")
    g.add_argument("--settle", type=float, default=1.5, help="seconds to reach speed at each step (default 1.5)")
    g.add_argument("--dwell", type=float, default=2.0, help="seconds of readings averaged per step (default 2)")
    g.add_argument("--readings", metavar="PORT|URL",
                   help="the scale / tachometer: serial port or pyserial URL printing CSV lines with a header")
    g.add_argument("--readings-baud", type=int, default=115200)
    g.add_argument("--columns", help="the readings' columns when the scale prints no header, e.g. rpm,thrust_g")
    g.add_argument("--out", type=Path, help="stand CSV to write (the --csv format); required with --live")
    g.add_argument("--yes", action="store_true", help="confirm the safety rules of --live without a prompt")
    g.add_argument("--baud", type=int, default=57600, help="vehicle serial baud rate")
    g.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the vehicle")


def parse_schedule(text: str) -> list[float]:
    import numpy as np

    try:
        if ":" in text:
            a, b, c = (float(v) for v in text.split(":"))
            if not c > 0:
                raise ValueError
            steps = list(np.arange(a, b + 0.5 * c, c))
        else:
            steps = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"--schedule {text!r}: expected START:STOP:STEP or a list like 10,20,30") from None
    if not steps or not all(0.0 < u <= 100.0 for u in steps):
        raise InputError(f"--schedule {text!r}: throttles must lie in (0, 100] %")
    return [float(u) for u in steps]


class _Readings:
    """CSV lines from the scale. A line of column names (any time: opening a port drops
    what was printed before) sets the header; number lines before one are dropped
    unless ``columns`` names them."""

    def __init__(self, url: str, baud: int, columns: list[str] | None, known: set[str]):
        import serial

        try:
            self.port = serial.serial_for_url(url, baudrate=baud, timeout=0.05)
        except (serial.SerialException, ValueError) as exc:
            raise InputError(f"--readings {url}: cannot open it ({exc})") from None
        self.header: list[str] | None = columns
        self.known = known
        self._buf = b""

    def lines(self) -> list[list[str]]:
        import serial

        try:
            self._buf += self.port.read(4096)
        except serial.SerialException as exc:
            raise InputError(f"--readings: the scale stopped answering ({exc})") from None
        out = []
        while b"\n" in self._buf:
            raw, self._buf = self._buf.split(b"\n", 1)
            cells = [c.strip() for c in next(csv.reader([raw.decode(errors="replace")]), [])]
            if not cells or not any(cells):
                continue
            if any(c in self.known for c in cells):
                self.header = cells
                continue
            if self.header is not None:
                out.append(cells)
        return out

    def close(self) -> None:
        self.port.close()


def _confirm(args: argparse.Namespace) -> None:
    if args.yes:
        return
    print(SAFETY, file=sys.stderr)
    if not sys.stdin.isatty():
        raise InputError("--live spins a motor: confirm the safety rules with --yes")
    if input("type YES to spin the motor: ").strip() != "YES":
        raise InputError("not confirmed; nothing spun")


def record(args: argparse.Namespace) -> Path:
    """Runs the schedule; returns the stand CSV it wrote."""
    import numpy as np

    from ..gcs.client import LinkTimeout, VehicleClient
    from ..mavlink.dialect import connect
    from .rotor import COLUMNS

    if args.out is None or args.readings is None:
        raise InputError("--live needs --readings PORT (the scale) and --out FILE (the stand CSV to write)")
    if not 1 <= args.motor <= 4:
        raise InputError(f"--motor {args.motor}: the vehicle has motors 1-4")
    if not (args.settle >= 0 and args.dwell > 0 and args.repeats >= 1 and args.settle + args.dwell <= 25):
        raise InputError("--settle >= 0, --dwell > 0, settle + dwell <= 25 s and --repeats >= 1")
    schedule = parse_schedule(args.schedule) * args.repeats
    _confirm(args)
    known = {h for c in COLUMNS for h, _, _ in c.choices}
    columns = [c.strip() for c in args.columns.split(",")] if args.columns else None
    if columns is not None and not set(columns) & known:
        raise InputError(f"--columns {args.columns}: name them as the stand CSV does ({', '.join(sorted(known))})")
    readings = _Readings(args.readings, args.readings_baud, columns, known)
    rows: list[list[float]] = []
    header: list[str] = []
    try:
        conn = connect(args.live, baud=args.baud, source_system=255, source_component=190)
    except Exception as exc:
        readings.close()
        raise InputError(f"cannot open {args.live}: {exc}") from None
    cl = VehicleClient(conn, timeout_s=args.timeout)
    d = cl.d
    stop = lambda: cl.command(MAV_CMD_DO_MOTOR_TEST, args.motor, 0, 0, 0, 1, 0)  # noqa: E731
    try:
        cl.wait_heartbeat()
        for k, u in enumerate(schedule):
            r = cl.command(MAV_CMD_DO_MOTOR_TEST, args.motor, d.MOTOR_TEST_THROTTLE_PERCENT, u,
                           args.settle + args.dwell + 0.5, 1, 0)
            if r != d.MAV_RESULT_ACCEPTED:
                raise InputError(f"the vehicle refused the motor test at {u:g} % (MAV_RESULT {r}): armed? see its "
                                 "STATUSTEXT")
            t_settle = time.monotonic() + args.settle
            while time.monotonic() < t_settle:
                readings.lines()
                cl._recv(["STATUSTEXT"], time.monotonic() + 0.05)
            got: list[list[str]] = []
            t_end = time.monotonic() + args.dwell
            while time.monotonic() < t_end:
                got += readings.lines()
                cl._recv(["STATUSTEXT"], time.monotonic() + 0.02)
            stop()
            if readings.header is None or not got:
                raise InputError(f"no readings from {args.readings} at {u:g} %: is the scale printing CSV lines "
                                 "with a header (e.g. rpm,thrust_g)?")
            cols = [h for h in readings.header if h in known and h != "throttle_pct"]
            if not header:
                header = ["throttle_pct", *cols]
            idx = [readings.header.index(h) for h in cols]
            vals = []
            for cells in got:
                try:
                    vals.append([float(cells[i]) for i in idx])
                except (ValueError, IndexError):
                    continue
            mean = np.nanmean(np.asarray(vals, dtype=float), axis=0) if vals else [float("nan")] * len(idx)
            rows.append([u, *[float(v) for v in mean]])
            print(f"  {k + 1}/{len(schedule)}: {u:5.1f} %  " +
                  "  ".join(f"{h} {v:.5g}" for h, v in zip(cols, mean)), file=sys.stderr)
            time.sleep(0.3)  # the rotor spins down between steps
    except LinkTimeout as exc:
        raise InputError(f"link {args.live}: {exc}") from None
    finally:
        try:
            stop()
        except Exception:
            pass  # the command's timeout stops the motor on the vehicle anyway
        conn.close()
        readings.close()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows([[repr(v) for v in r] for r in rows])
    return args.out
