"""Load the firmware's host build (libah_fw.so) through cffi.

The firmware's drivers, protocol code and the sim HAL are C++; `firmware/hostlib/`
gives them an extern "C" surface, one header per part (sensors_api.h, app_api.h, ...)
that its .cpp includes. Each Python module that drives a part reads that header with
``header_cdef(name)`` (never a hand-kept copy) and gets its own cffi library object
over the same shared object with ``load(cdef)`` (ABI mode: no compiler needed at
import; tests/firmware/hostlib/test_fwlib_headers.py checks headers and exports agree).

Where the library and the declarations come from, first found wins:
  1. ``$AEROHOOK_FWLIB`` (the library only: an override);
  2. the installed package: ``aerohook/fw/lib/libah_fw.so`` and
     ``aerohook/fw/lib/declarations.json``, which ``pip wheel .`` builds into the
     wheel (tools/build_fwlib.py);
  3. the checkout this module lives in: ``build/host/libah_fw.so`` (`make fwlib`)
     and the headers under ``firmware/hostlib``.
"""
from __future__ import annotations

import json
import os
import re
from functools import lru_cache
from pathlib import Path

__all__ = ["library_path", "library_key", "load", "header_cdef", "cdef_from_header", "expand_includes"]

_ENV = "AEROHOOK_FWLIB"
_PACKAGED = Path(__file__).resolve().parent / "lib"
_HOSTLIB = Path("firmware") / "hostlib"


def _checkouts() -> list[Path]:
    """The folders above this module, then the working folder (a checkout if any holds one)."""
    return [*Path(__file__).resolve().parents, Path.cwd()]


# where library_path() found the library, by working folder (the last place it looks): the
# search costs about 0.1 ms of file checks, and every device model a Sitl builds asks
_FOUND: dict[str, Path] = {}


def library_path() -> Path:
    """Where the firmware host library is: $AEROHOOK_FWLIB, the packaged copy, else
    build/host/ of the checkout."""
    env = os.environ.get(_ENV)
    if env:
        return Path(env)
    cwd = os.getcwd()
    hit = _FOUND.get(cwd)
    if hit is not None:
        return hit
    packaged = _PACKAGED / "libah_fw.so"
    if packaged.is_file():
        _FOUND[cwd] = packaged
        return packaged
    for root in _checkouts():
        cand = root / "build" / "host" / "libah_fw.so"
        if cand.is_file():
            _FOUND[cwd] = cand
            return cand
    raise FileNotFoundError(
        "the firmware host library libah_fw.so was not found: install the aerohook wheel, run `make fwlib` in "
        f"the aerohook checkout, or set {_ENV} to its path")


def library_key(path: str | Path | None = None) -> str:
    """The library a caller means, as the string the caches here and in aerohook.sim key on."""
    return str(path or library_path())


_LOADED: dict[tuple[str, str], tuple[object, object]] = {}


def load(cdef: str, path: str | Path | None = None):
    """(ffi, lib) for the given declarations over the firmware host library.

    Parsed once per (declarations, library) in a process: the pycparser pass costs
    tens of ms per header, and the device models of every Sitl asked for it again on
    each construction (a campaign worker paid it on every run). Sharing is safe: an
    ffi holds only types, and dlopen of one path is one handle whatever the caller."""
    key = (cdef, library_key(path))
    hit = _LOADED.get(key)
    if hit is not None:
        return hit
    import cffi  # imported on first use: `import aerohook.fw...` stays cheap

    ffi = cffi.FFI()
    ffi.cdef(cdef)
    lib = ffi.dlopen(key[1])
    _LOADED[key] = (ffi, lib)
    return ffi, lib


def cdef_from_header(text: str) -> str:
    """cffi declarations from a hostlib header: the headers are plain C inside
    ``extern "C"``; preprocessor lines, the C++ guard and ``//`` comments are dropped."""
    text = re.sub(r"^\s*#.*$", "", text, flags=re.M)          # preprocessor lines
    text = re.sub(r'^\s*extern "C" \{\s*$|^\}\s*$', "", text, flags=re.M)
    return re.sub(r"//[^\n]*", "", text)


_INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]+"([^"]+)"[ \t]*$', re.M)


def expand_includes(text: str, src: Path) -> str:
    """The header with each firmware header it includes by a path under ``src``
    (firmware/src: ``#include "mission/mission_description.h"``) written in its place:
    a struct the firmware declares once is then part of the C surface Python reads."""
    def inline(m: re.Match) -> str:
        path = src / m.group(1)
        return expand_includes(path.read_text(), src) if path.is_file() else m.group(0)
    return _INCLUDE.sub(inline, text)


@lru_cache(maxsize=1)
def _packaged_declarations() -> dict[str, str] | None:
    path = _PACKAGED / "declarations.json"
    if not path.is_file():
        return None
    return json.loads(path.read_text(encoding="utf-8"))


def _checkout_header(name: str) -> Path | None:
    for root in _checkouts():
        base = root / _HOSTLIB
        if base.is_dir():
            direct = base / name
            if direct.is_file():
                return direct
            found = sorted(base.rglob(name))  # hostlib is split into folders by job
            if found:
                return found[0]
    return None


def header_cdef(name: str) -> str:
    """The cffi declarations of a firmware/hostlib header (``sensors_api.h``, ...),
    from the installed package's declarations or the checkout's header, so Python
    never keeps a second copy of the C surface that could drift from what the
    library was compiled with."""
    packaged = _packaged_declarations()
    if packaged is not None:
        if name not in packaged:
            raise FileNotFoundError(f"{name}: not among the installed firmware declarations")
        return packaged[name]
    hdr = _checkout_header(name)
    if hdr is None:
        raise FileNotFoundError(f"{_HOSTLIB / name} not found: install the aerohook wheel or run from the checkout")
    src = next(p for p in hdr.parents if p.name == "firmware") / "src"
    return cdef_from_header(expand_includes(hdr.read_text(), src))
