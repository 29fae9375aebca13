"""``aerohook flash``: build the Teensy 4.0 firmware and load it.

Without an argument it builds ``build/teensy/firmware.hex`` with ``make teensy`` in
the aerohook checkout (PJRC's core, our HAL, the firmware and shared_c; see
docs/bringup.md) and loads it with PJRC's ``teensy_loader_cli`` (Debian/Ubuntu
package teensy-loader-cli). With a .hex it loads that file. Either way the image is
checked first: a hex that is not a Teensy 4.0 program (wrong board, wrong address
range, not a boot image, a corrupt file) is refused and nothing is written.

The loader waits for the board in its bootloader: press the Teensy's program button
if it does not reboot into it by itself. When no board appears within --wait
seconds (default 30) the command stops and says what to check. ``--pio`` builds and
uploads through PlatformIO instead (``pio run -e teensy40 -t upload``).
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

NO_BOARD_HELP = ("no Teensy 4.0 appeared within {wait:g} s. Check that it is plugged in with a USB data cable "
                 "(not a charge-only one), press its program button (the loader then sees the bootloader), and on "
                 "Linux install PJRC's udev rule (00-teensy.rules) so a normal user may open the board.")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("flash", help="build the Teensy 4.0 firmware (make teensy) and load it with teensy_loader_cli",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("hex", nargs="?", type=Path, help="a prebuilt .hex to load instead of building")
    p.add_argument("--project", type=Path, default=None, help="the aerohook checkout (default: found from here)")
    p.add_argument("--wait", type=float, default=30.0, help="seconds to wait for the board (default 30)")
    p.add_argument("--pio", action="store_true", help="build and upload with PlatformIO instead")
    p.add_argument("--env", default="teensy40", help="PlatformIO environment for --pio (default teensy40)")
    p.set_defaults(func=run)


def _checkout(start: Path) -> Path | None:
    for d in [start, *start.parents]:
        if (d / "platformio.ini").is_file() and (d / "mk" / "teensy.mk").is_file():
            return d
    return None


def _fail(msg: str, code: int = 2) -> int:
    print(f"aerohook flash: {msg}", file=sys.stderr)
    return code


def _project(args: argparse.Namespace) -> Path | None:
    return args.project or _checkout(Path.cwd()) or _checkout(Path(__file__).resolve())


def _pio(args: argparse.Namespace) -> int:
    pio = shutil.which("pio") or shutil.which("platformio")
    if pio is None:
        return _fail("PlatformIO was not found. Install it with `pip install platformio` (it fetches the Teensy "
                     "platform and toolchain on first use), or leave out --pio to build with make teensy.")
    project = _project(args)
    if project is None:
        return _fail("no aerohook checkout found; run it inside the checkout or give --project")
    return subprocess.call([pio, "run", "-e", args.env, "-t", "upload", "-d", str(project)])


def _build(args: argparse.Namespace) -> Path | None:
    project = _project(args)
    if project is None:
        _fail("no aerohook checkout found to build in; run it inside the checkout, give --project, or pass a .hex")
        return None
    make = shutil.which("make")
    if make is None:
        _fail("make was not found; run tools/bootstrap.sh in the checkout first")
        return None
    print(f"aerohook flash: building with make teensy in {project}", flush=True)
    if subprocess.call([make, "-C", str(project), "teensy"]) != 0:
        _fail("make teensy failed (its output is above); nothing was flashed")
        return None
    return project / "build" / "teensy" / "firmware.hex"


def run(args: argparse.Namespace) -> int:
    from ..board.ihex import HexError, read_hex, teensy40_problems

    if not args.wait > 0:
        return _fail(f"--wait must be a positive number of seconds, not {args.wait}")
    if args.pio:
        return _pio(args)
    hexfile = args.hex if args.hex is not None else _build(args)
    if hexfile is None:
        return 2
    if not hexfile.is_file():
        return _fail(f"{hexfile}: no such file")
    try:
        problems = teensy40_problems(read_hex(hexfile))
    except HexError as exc:
        return _fail(f"refusing a corrupt hex file: {exc}")
    if problems:
        return _fail(f"refusing {hexfile}: not a Teensy 4.0 image ({'; '.join(problems)})")
    loader = shutil.which("teensy_loader_cli")
    if loader is None:
        return _fail("teensy_loader_cli was not found on PATH. Install it (Debian/Ubuntu: "
                     "`sudo apt install teensy-loader-cli`, or run tools/bootstrap.sh) or load the hex with "
                     "PJRC's Teensy Loader.")
    print(f"aerohook flash: loading {hexfile}; press the Teensy's program button if it does not start by itself",
          flush=True)
    try:
        rc = subprocess.run([loader, "--mcu=TEENSY40", "-w", "-v", str(hexfile)], timeout=args.wait).returncode
    except subprocess.TimeoutExpired:
        return _fail(NO_BOARD_HELP.format(wait=args.wait), 3)
    if rc != 0:
        return _fail(f"teensy_loader_cli failed (exit {rc}); the board keeps its previous firmware", 1)
    print("aerohook flash: done; the Teensy reboots into the new firmware")
    return 0
