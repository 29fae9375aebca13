"""``aerohook flash``: build and flash the Teensy 4.0.

Without an argument it runs PlatformIO in the checkout (`pio run -e teensy40 -t
upload`, which builds firmware + shared_c and generates MAVLink and parameters
first); with a .hex file it hands that to PJRC's `teensy_loader_cli`.
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("flash", help="build and flash the Teensy 4.0 (PlatformIO, or teensy_loader_cli for a .hex)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("hex", nargs="?", type=Path, help="a prebuilt .hex to load instead of building")
    p.add_argument("--project", type=Path, default=None, help="the aerohook checkout (default: found from here)")
    p.add_argument("--env", default="teensy40", help="PlatformIO environment (default teensy40)")
    p.set_defaults(func=run)


def _checkout(start: Path) -> Path | None:
    for d in [start, *start.parents]:
        if (d / "platformio.ini").is_file():
            return d
    return None


def run(args: argparse.Namespace) -> int:
    if args.hex is not None:
        if not args.hex.is_file() or args.hex.suffix.lower() != ".hex":
            print(f"aerohook flash: {args.hex} is not a .hex file", file=sys.stderr)
            return 2
        loader = shutil.which("teensy_loader_cli")
        if loader is None:
            print("aerohook flash: teensy_loader_cli was not found on PATH. Install it (Debian/Ubuntu: "
                  "`sudo apt install teensy-loader-cli`) or flash with the Teensyduino loader.", file=sys.stderr)
            return 2
        print("aerohook flash: press the Teensy's program button if it does not start by itself")
        return subprocess.call([loader, "--mcu=TEENSY40", "-w", "-v", str(args.hex)])
    pio = shutil.which("pio") or shutil.which("platformio")
    if pio is None:
        print("aerohook flash: PlatformIO was not found. Install it with `pip install platformio` (it fetches the "
              "Teensy platform and toolchain on first use), or pass a prebuilt .hex to use teensy_loader_cli.",
              file=sys.stderr)
        return 2
    project = args.project or _checkout(Path.cwd()) or _checkout(Path(__file__).resolve())
    if project is None:
        print("aerohook flash: no platformio.ini found; run it inside the aerohook checkout or give --project",
              file=sys.stderr)
        return 2
    return subprocess.call([pio, "run", "-e", args.env, "-t", "upload", "-d", str(project)])
