"""Output folders and files that cannot lie.

- ``OutputLock``: one run per output folder. A lock file ``.aerohook.lock`` names the
  owner's PID; a second run is refused while that process lives (a stale lock of a
  dead process is taken over).
- ``write_atomic`` / ``savefig_atomic``: the file appears whole or not at all (a
  temporary file in the same folder, fsync, rename), so a reader never sees half a
  summary and a full disk never leaves one.
- ``StreamedFile``: a file written while the run goes (the tlog) lives under
  ``NAME.partial`` and becomes ``NAME`` when closed cleanly; after a write error it is
  renamed ``NAME.truncated``, so what is left says what it is.

Every write error becomes a one-line ``UserError`` naming the path and the errno.
"""
from __future__ import annotations

import os
import socket
from pathlib import Path
from typing import Any, Callable

from .cli_errors import UserError, os_error_text

__all__ = ["OutputLock", "write_atomic", "savefig_atomic", "StreamedFile", "LOCK_NAME"]

LOCK_NAME = ".aerohook.lock"


def _alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's process: alive
    return True


class OutputLock:
    """Exclusive use of an output folder for the lifetime of the ``with`` block."""

    def __init__(self, folder: str | Path, what: str = "aerohook"):
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        self.what = what
        self._held = False

    def acquire(self) -> "OutputLock":
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise UserError(os_error_text(e, "cannot create output folder")) from None
        for _ in range(3):  # create, or take over a stale lock, racing other runs fairly
            try:
                fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                owner = self._owner()
                if owner is not None and _alive(owner) and owner != os.getpid():
                    raise UserError(f"output folder {self.folder} is in use by process {owner} "
                                    f"(lock file {self.path}); wait for it or choose another --out") from None
                try:  # stale (its process is gone) or unreadable: remove and retry
                    self.path.unlink()
                except FileNotFoundError:
                    pass
                continue
            except OSError as e:
                raise UserError(os_error_text(e, "cannot lock output folder")) from None
            try:
                os.write(fd, f"{os.getpid()}\n{socket.gethostname()}\n{self.what}\n".encode())
            except OSError as e:
                os.close(fd)
                self.path.unlink(missing_ok=True)
                raise _write_error(e, self.path) from None
            os.close(fd)
            self._held = True
            return self
        raise UserError(f"output folder {self.folder}: could not take the lock {self.path}")

    def _owner(self) -> int | None:
        try:
            first = self.path.read_text().split("\n", 1)[0]
            return int(first)
        except (OSError, ValueError):
            return None

    def release(self) -> None:
        if self._held and self._owner() == os.getpid():
            self.path.unlink(missing_ok=True)
        self._held = False

    def __enter__(self) -> "OutputLock":
        return self.acquire()

    def __exit__(self, *exc: Any) -> None:
        self.release()


def _write_error(e: OSError, path: Path) -> UserError:
    """'cannot write PATH: [Errno N] reason (ENAME)', naming the file the user asked for."""
    return UserError(os_error_text(OSError(e.errno, e.strerror, str(path)), "cannot write"))


def _publish(path: Path, tmp: Path, write: Callable[[Path], None]) -> Path:
    """write(tmp), fsync it, rename it to path: whole or not at all."""
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise _write_error(e, path) from None
    return path


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """``data`` into ``path`` whole or not at all; UserError naming ``path`` on failure."""
    path = Path(path)
    raw = data.encode() if isinstance(data, str) else bytes(data)
    return _publish(path, path.with_name(f".{path.name}.{os.getpid()}.tmp"), lambda t: t.write_bytes(raw))


def savefig_atomic(fig, path: str | Path, **kwargs: Any) -> Path:
    """``fig.savefig`` through a temporary file in the same folder (same format suffix)."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    return _publish(path, tmp, lambda t: fig.savefig(t, **kwargs))


class StreamedFile:
    """The names of a file written during a run: ``partial`` while it is written,
    ``final`` once ``commit()`` renames it, ``truncated`` after ``mark_truncated()``."""

    def __init__(self, final: str | Path):
        self.final = Path(final)
        self.partial = self.final.with_name(self.final.name + ".partial")
        self.truncated = self.final.with_name(self.final.name + ".truncated")
        self.partial.unlink(missing_ok=True)  # a crashed run's leftover (the lock makes it ours)

    def commit(self) -> Path:
        try:
            os.replace(self.partial, self.final)
            self.truncated.unlink(missing_ok=True)
        except OSError as e:
            raise _write_error(e, self.final) from None
        return self.final

    def mark_truncated(self) -> Path | None:
        try:
            os.replace(self.partial, self.truncated)
            return self.truncated
        except OSError:
            return None
