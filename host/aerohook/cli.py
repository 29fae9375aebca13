"""The ``aerohook`` console script: one entry point, one sub-command per job.

Each sub-command is a module ``aerohook/commands/<name>_cmd.py`` whose
``register(sub)`` adds the sub-parser ``<name>``; modules are discovered, never
listed here, so adding one does not touch the others.

Parsing imports only what it needs: ``aerohook sim ...`` imports ``sim_cmd`` and no
other command module, and the command list of ``aerohook --help`` is read from each
module's ``add_parser("<name>", help=...)`` call in its source, without importing it
(a module whose help cannot be read that way is imported and registered as before).
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import sys
TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (start-up time)
if TYPE_CHECKING:
    from typing import Callable, Sequence

from . import __version__

__all__ = ["main", "build_parser", "command_modules"]

_SUFFIX = "_cmd"


def command_modules() -> dict[str, str]:
    """Sub-command name -> module name, for every ``commands/<name>_cmd.py``."""
    from . import commands

    # a directory listing, not pkgutil (which imports typing and inspect: start-up time)
    found = sorted({f[:-3] for d in commands.__path__ for f in os.listdir(d) if f.endswith(_SUFFIX + ".py")})
    return {m[: -len(_SUFFIX)]: f"{commands.__name__}.{m}" for m in found if not m.startswith("_")}


def _register(sub: argparse._SubParsersAction, module: str) -> None:
    mod = importlib.import_module(module)
    register: Callable[[argparse._SubParsersAction], None] | None = getattr(mod, "register", None)
    if register is not None:
        register(sub)


_STR = r"\"[^\"\\\n]*\"|'[^'\\\n]*'"  # a plain one-line string literal (no escapes, no prefix)


def _help_of(module: str, name: str) -> str | None:
    """The ``help=`` text of ``add_parser("name", help=...)`` in the module's source
    (adjacent literals joined), or None when it is not plain string literals there."""
    import re

    spec = importlib.util.find_spec(module)
    if spec is None or not spec.origin or not spec.origin.endswith(".py"):
        return None
    with open(spec.origin, encoding="utf-8") as fh:
        src = fh.read()
    m = re.search(r"add_parser\(\s*[\"']" + re.escape(name) + r"[\"']\s*,\s*help=((?:\s*(?:" + _STR + r"))+)\s*[,)]", src)
    if m is None:
        return None
    return "".join(piece[1:-1] for piece in re.findall(_STR, m.group(1)))


def _chosen(argv: Sequence[str]) -> str | None:
    """The sub-command argv names (the first word that is not a top-level option)."""
    for a in argv:
        if a == "--":
            return None
        if not a.startswith("-"):
            return a
    return None


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The command-line parser. Without ``argv`` every sub-command is registered; with
    it only what parsing ``argv`` needs (the chosen command's module, or the command
    list for the top-level help)."""
    parser = argparse.ArgumentParser(
        prog="aerohook",
        description="aerohook: flight stack of an unmanned aerial manipulator (simulator, ground station, tools)",
    )
    parser.add_argument("--version", action="version", version=f"aerohook {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the Python traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    modules = command_modules()
    chosen = _chosen(argv) if argv is not None else None
    if argv is None or (chosen is not None and chosen not in modules):
        for name in modules:  # everything (an unknown command lists every choice)
            _register(sub, modules[name])
    elif chosen is not None:
        _register(sub, modules[chosen])
    else:  # top-level help or no command: the list only
        for name, module in modules.items():
            text = _help_of(module, name)
            if text is None:
                _register(sub, module)
            else:
                sub.add_parser(name, help=text)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args_in = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(args_in)
    args = parser.parse_args(args_in)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    from .cli_errors import guard  # one error boundary: one line and exit 2 for a user error

    return guard(lambda: args.func(args), debug=bool(getattr(args, "debug", False)))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
