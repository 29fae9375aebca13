"""The ``aerohook`` console script: one entry point, one sub-command per job.

Sub-commands register themselves in ``COMMANDS`` below through small modules under
``aerohook.commands`` so that adding one does not touch the others.
"""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from typing import Callable, Sequence

from . import __version__

__all__ = ["main", "build_parser"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="aerohook",
        description="aerohook: flight stack of an unmanned aerial manipulator (simulator, ground station, tools)",
    )
    parser.add_argument("--version", action="version", version=f"aerohook {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the Python traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    from . import commands

    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{commands.__name__}.{info.name}")
        register: Callable[[argparse._SubParsersAction], None] | None = getattr(mod, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    from .cli_errors import guard  # one error boundary: one line and exit 2 for a user error

    return guard(lambda: args.func(args), debug=bool(getattr(args, "debug", False)))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
