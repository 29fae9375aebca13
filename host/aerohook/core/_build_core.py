"""cffi (API mode) builder for ``aerohook.core._core``: every shared_c source, one extension.

The cdef is not written by hand: the public headers are run through the C
preprocessor with ``AH_CFFI_CDEF`` defined (which hides system includes), and
integer ``#define AH_*`` constants are appended so Python sees the same sizes as
C. Adding a header under shared_c/include/aerohook/ and sources under
shared_c/src/flight/ or src/sim/ is all it takes for a new module to appear in
``aerohook.core._core.lib``.
"""
from __future__ import annotations

import glob
import os
import re
import shutil
import subprocess
import tempfile

import cffi

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
INCLUDE = os.path.join(ROOT, "shared_c", "include")
HEADERS = sorted(glob.glob(os.path.join(INCLUDE, "aerohook", "*.h")))
# setuptools wants paths relative to setup.py
# (every folder below src/: what flies and what only simulates are compiled alike here)
SOURCES = sorted(os.path.relpath(p, ROOT) for p in glob.glob(os.path.join(ROOT, "shared_c", "src", "**", "*.c"),
                                                             recursive=True))
# every header a source includes, so that build_ext recompiles after a header-only edit
# (it compares the extension with its sources and these, nothing else)
DEPENDS = sorted(os.path.relpath(p, ROOT) for p in HEADERS + glob.glob(os.path.join(ROOT, "shared_c", "src", "**", "*.h"),
                                                                        recursive=True))
_DEFINE = re.compile(r"^\s*#\s*define\s+(AH_[A-Z0-9_]+)\s+\(?(-?(?:0x[0-9A-Fa-f]+|[0-9]+))[uUlL]*\)?\s*(?:/\*.*)?$")


def _preprocess() -> str:
    cc = os.environ.get("CC", "cc").split()[0]
    if shutil.which(cc) is None:
        cc = "gcc"
    with tempfile.NamedTemporaryFile("w", suffix=".h", delete=False) as fh:
        for h in HEADERS:
            fh.write(f'#include "aerohook/{os.path.basename(h)}"\n')
        name = fh.name
    try:
        out = subprocess.run(
            [cc, "-E", "-P", "-DAH_CFFI_CDEF", "-I", INCLUDE, name],
            check=True, capture_output=True, text=True,
        ).stdout
    finally:
        os.unlink(name)
    return out


def _int_defines() -> str:
    lines = []
    seen = set()
    for h in HEADERS:
        with open(h, encoding="utf-8") as fh:
            for line in fh:
                m = _DEFINE.match(line)
                if m and m.group(1) not in seen:
                    seen.add(m.group(1))
                    lines.append(f"#define {m.group(1)} {int(m.group(2), 0)}")
    return "\n".join(lines)


def make_ffi() -> cffi.FFI:
    ffi = cffi.FFI()
    ffi.cdef(_preprocess() + "\n" + _int_defines())
    includes = "\n".join(f'#include "aerohook/{os.path.basename(h)}"' for h in HEADERS)
    ffi.set_source(
        "aerohook.core._core",
        includes,
        sources=SOURCES,
        depends=DEPENDS,
        include_dirs=[os.path.relpath(INCLUDE, ROOT)],
        extra_compile_args=["-std=c99", "-O2", "-Wall", "-Wextra"],
        libraries=["m"],
    )
    return ffi


ffibuilder = make_ffi()

if __name__ == "__main__":
    ffibuilder.compile(tmpdir=os.path.join(ROOT, "build", "cffi"), verbose=True)
