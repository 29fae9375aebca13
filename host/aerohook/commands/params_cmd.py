"""``aerohook params``: print the default vehicle parameters (SI) as JSON."""
from __future__ import annotations

import argparse
import json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("params", help="print the default vehicle parameters (JSON, SI units)")
    p.add_argument("--file", help="a parameter TOML file instead of the default")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import params

    prm = params.load(args.file) if args.file else params.default()
    d = prm.to_dict()
    d["derived"] = {"total_mass": prm.total_mass, "hover_throttle_percent": prm.hover_throttle()}
    print(json.dumps(d, indent=2, allow_nan=False))  # strict JSON: the checks keep every number finite
    return 0
