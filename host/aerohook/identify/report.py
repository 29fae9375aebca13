"""What every identify / calibrate command does with a result: one JSON object on
stdout (``--json``) or the human summary, the figures (``--plot DIR``) and the
vehicle overlay (``--write-vehicle FILE``), in that order and only once the whole
computation has succeeded (bad input writes nothing)."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Callable

from . import InputError

__all__ = ["add_output_args", "emit", "run_guarded"]


def add_output_args(p: argparse.ArgumentParser, plots: bool = True) -> None:
    p.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    if plots:
        p.add_argument("--plot", metavar="DIR", type=Path, help="write the figures (PNG) into DIR")
    p.add_argument("--write-vehicle", metavar="FILE", type=Path,
                   help="write (or update) a vehicle overlay TOML with the identified values; "
                        "`aerohook sim --vehicle FILE` flies it, `aerohook param push FILE` sends it to the vehicle")


def emit(args: argparse.Namespace, result: dict[str, Any], lines: list[str],
         plot: Callable[[Path], list[Path]] | None, overlay: dict[str, Any] | None, header: str) -> int:
    """Prints, plots and writes the overlay; returns the exit status."""
    from . import vehicle_overlay

    written: list[str] = []
    if args.write_vehicle is not None:  # first: it is the one that can still refuse (atomic write)
        if overlay is None:
            raise InputError("nothing in this result goes into a vehicle overlay")
        vehicle_overlay.write(args.write_vehicle, overlay, header)
        written.append(str(args.write_vehicle))
    if getattr(args, "plot", None) is not None and plot is not None:
        written += [str(p) for p in plot(args.plot)]
    if args.json:
        out = dict(result)
        out["written"] = written
        print(json.dumps(out, allow_nan=False))
        for w in result.get("warnings", []) or []:
            print(f"warning: {w}", file=sys.stderr)
    else:
        for ln in lines:
            print(ln)
        for w in written:
            print(f"  wrote {w}")
    return 0


def run_guarded(prog: str, fn: Callable[[], int]) -> int:
    """Runs ``fn``; an InputError (or a missing file) becomes one line on stderr and exit 2."""
    try:
        return fn()
    except InputError as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"{prog}: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return 2
