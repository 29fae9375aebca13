"""The command line's one error boundary.

Every sub-command runs inside ``guard``: a user error (a bad file, path, value or
option, a full disk) prints one line on stderr and exits 2, a bug prints one line and
exits 1; only ``aerohook --debug ...`` shows the traceback. Code below the boundary
raises ``UserError`` (or a subclass) with a message that names what was wrong and
where; ``OSError`` is a user error too (the message names the path and the errno).
Kept free of heavy imports: the console script imports it on every start.
"""
from __future__ import annotations

import difflib
import errno as _errno
import sys
from typing import Callable, Iterable

__all__ = ["UserError", "guard", "did_you_mean", "os_error_text", "EXIT_USER", "EXIT_BUG"]

EXIT_USER = 2  # the conventional "usage" status (argparse uses it too)
EXIT_BUG = 1


class UserError(Exception):
    """A mistake of the user's, explained in one line (no traceback needed)."""


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """' (did you mean 'x'?)' for the closest choice, or ''."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def os_error_text(e: OSError, what: str = "") -> str:
    """'cannot write out/x.json: [Errno 28] No space left on device (ENOSPC)'."""
    name = _errno.errorcode.get(e.errno or 0, "")
    path = e.filename if e.filename is not None else ""
    head = f"{what} {path}".strip() if what else (str(path) or "I/O error")
    reason = e.strerror or str(e)
    code = f"[Errno {e.errno}] " if e.errno is not None else ""
    return f"{head}: {code}{reason}" + (f" ({name})" if name else "")


def _one_line(text: str) -> str:
    return " ".join(str(text).split()) or "error"


def guard(fn: Callable[[], int], debug: bool = False, prog: str = "aerohook") -> int:
    """Run ``fn`` and turn what it raises into an exit status and one line on stderr."""
    if debug:
        return int(fn() or 0)
    try:
        return int(fn() or 0)
    except UserError as e:
        print(f"{prog}: {_one_line(str(e))}", file=sys.stderr)
        return EXIT_USER
    except OSError as e:
        print(f"{prog}: {_one_line(os_error_text(e))}", file=sys.stderr)
        return EXIT_USER
    except SystemExit as e:  # sub-commands that still say `raise SystemExit("...")`
        if isinstance(e.code, str):
            print(_one_line(e.code), file=sys.stderr)
            return EXIT_USER
        return int(e.code or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # noqa: BLE001 - the boundary: a bug, said in one line
        print(f"{prog}: internal error: {type(e).__name__}: {_one_line(str(e))} (run with --debug for the traceback)",
              file=sys.stderr)
        return EXIT_BUG
