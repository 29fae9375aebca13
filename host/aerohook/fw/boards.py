"""The simulated boards (instances) of the firmware host library, as Python holds them.

Every call of the library acts on the selected board (firmware/hostlib/capi/instance_api.h).
A Sitl creates a board of its own and selects it; device models and driver wrappers made
outside a Sitl (tests, tools, notebooks) live on whichever board is selected when they are
made, and that may be the board of a Sitl the program has already dropped. A Sitl sits in
reference cycles, so its board is freed at some later garbage collection, and from then on
the library would answer their calls from the default board (a servo chain with no servos,
chips nobody enabled).

So an object made on a board holds that board: ``hold()`` returns the handle of the board
selected now, which the object keeps for as long as it lives; the board is freed when the
last of its holders goes. The default board belongs to the process (``hold()`` returns None).
"""
from __future__ import annotations

import weakref
from functools import lru_cache
from pathlib import Path
from typing import Any

from . import fwlib

__all__ = ["register", "hold", "live"]

# (library path, board address) -> the cffi handle whose collection frees the board
_LIVE: "weakref.WeakValueDictionary[tuple[str, int], Any]" = weakref.WeakValueDictionary()


@lru_cache(maxsize=None)
def _current(key: str) -> tuple[Any, Any]:
    """(ffi, ah_sim_instance_current) of the library at key: the header is read once, not at
    every device a Sitl builds."""
    ffi, lib = fwlib.load(fwlib.header_cdef("instance_api.h"), key)
    return ffi, lib.ah_sim_instance_current


def register(ffi: Any, handle: Any, path: str | Path | None = None) -> Any:
    """Note a board's owning handle (an ``ffi.gc`` cdata whose collection frees the board), so that
    objects made while it is selected can hold it. Returns the handle."""
    _LIVE[(fwlib.library_key(path), int(ffi.cast("uintptr_t", handle)))] = handle
    return handle


def hold(path: str | Path | None = None) -> Any | None:
    """The owning handle of the board selected now in the library at ``path``, for the caller to
    keep; None for the default board or one Python does not own."""
    if not _LIVE:  # no Python-owned board alive: the selected one is the default (or a caller's own)
        return None
    key = fwlib.library_key(path)
    ffi, current = _current(key)
    return _LIVE.get((key, int(ffi.cast("uintptr_t", current()))))


def live() -> int:
    """How many Python-owned boards are alive (all libraries)."""
    return len(_LIVE)
