"""``aerohook calibrate``: sensor calibrations. ``calibrate camera`` (ChArUco -> camera.yaml) comes
from aerohook.vision.calibrate_cli; the IMU and magnetometer calibrations join here."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    from ..vision.calibrate_cli import add_camera_parser

    p = sub.add_parser("calibrate", help="calibrations: `aerohook calibrate camera` (ChArUco -> camera.yaml)")
    cs = p.add_subparsers(dest="calibrate_command", metavar="WHAT")
    add_camera_parser(cs)
    p.set_defaults(func=lambda a: (p.print_help(), 0)[1])
