"""Load the firmware's host build (build/host/libah_fw.so, `make fwlib`) through cffi.

The firmware's drivers, protocol code and the sim HAL are C++; `firmware/hostlib/`
gives them an extern "C" surface, one header per part (sensors_api.h, app_api.h, ...)
that its .cpp includes. Each Python module that drives a part reads that header with
``header_cdef(name)`` (never a hand-kept copy) and gets its own cffi library object
over the same shared object with ``load(cdef)`` (ABI mode: no compiler needed at
import; tests/firmware/hostlib/test_fwlib_headers.py checks headers and exports agree).
"""
from __future__ import annotations

import os
import re
from pathlib import Path

import cffi

__all__ = ["library_path", "load", "header_cdef"]

_ENV = "AEROHOOK_FWLIB"


def library_path() -> Path:
    """Where the firmware host library is: $AEROHOOK_FWLIB, else build/host/ of the checkout."""
    env = os.environ.get(_ENV)
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    for root in [Path.cwd(), *here.parents]:
        cand = root / "build" / "host" / "libah_fw.so"
        if cand.is_file():
            return cand
    raise FileNotFoundError(
        "the firmware host library build/host/libah_fw.so was not found: run `make fwlib` in the aerohook "
        f"checkout (or set {_ENV} to its path)")


def load(cdef: str, path: str | Path | None = None) -> tuple[cffi.FFI, object]:
    """(ffi, lib) for the given declarations over the firmware host library."""
    ffi = cffi.FFI()
    ffi.cdef(cdef)
    lib = ffi.dlopen(str(path or library_path()))
    return ffi, lib


_HOSTLIB = Path("firmware") / "hostlib"


def header_cdef(name: str) -> str:
    """The cffi declarations of a firmware/hostlib header (``sensors_api.h``, ...).

    The headers are plain C inside ``extern "C"``: preprocessor lines, the C++ guard
    and ``//`` comments are dropped, so Python never keeps a second copy of the C
    surface that could drift from what the library was compiled with."""
    here = Path(__file__).resolve()
    for root in [Path.cwd(), *here.parents]:
        hdr = root / _HOSTLIB / name
        if hdr.is_file():
            text = hdr.read_text()
            break
    else:
        raise FileNotFoundError(f"{_HOSTLIB / name} not found: run from the aerohook checkout")
    text = re.sub(r"^\s*#.*$", "", text, flags=re.M)          # preprocessor lines
    text = re.sub(r'^\s*extern "C" \{\s*$|^\}\s*$', "", text, flags=re.M)
    return re.sub(r"//[^\n]*", "", text)
