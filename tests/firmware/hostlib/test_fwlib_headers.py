"""One C surface per host-library API: the firmware/hostlib headers Python reads with
``fwlib.header_cdef`` are the only description of libah_fw.so's extern "C" functions.

A header's functions must all exist in the library (declared-but-undefined fails here,
not at the first call), its .cpp must include it (so g++ rejects a definition that
differs from the declaration), every extern "C" function the hostlib objects define must
be declared by exactly one header (none exported past Python's view, none declared
twice, which would clash when two surfaces share one cffi FFI), and no Python module may
keep a hand-written copy of a declaration."""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import cffi
import pytest

from aerohook.fw import fwlib

ROOT = Path(__file__).resolve().parents[3]
HOSTLIB = ROOT / "firmware" / "hostlib"
OBJ_DIR = ROOT / "build" / "fwlib" / "obj" / "firmware" / "hostlib"
LIBRARY = ROOT / "build" / "host" / "libah_fw.so"
PACKAGE = ROOT / "host" / "aerohook"

# a C surface header opens an extern "C" block on a line of its own (sim_hal.h & co. are C++)
# (the library is split by job into hal/, capi/ and chips/; a header's .cpp sits next to it)
HEADERS = {p.name: p for p in HOSTLIB.rglob("*.h") if re.search(r'^extern "C" \{$', p.read_text(), re.M)}
SURFACES = sorted(HEADERS)


def _functions(header: str) -> list[str]:
    ffi = cffi.FFI()
    ffi.cdef(fwlib.header_cdef(header))
    return sorted(k.split(" ", 1)[1] for k in ffi._parser._declarations if k.startswith("function "))


@pytest.fixture(scope="module")
def library(make_target):
    make_target("fwlib")
    return LIBRARY


def test_surfaces_found():
    # the wrappers' headers (fw_sensors, fw_mavlink, fw_dynamixel, fw_esc, fw_mission, the SITL
    # and its fast paths) must all be recognised, or the checks below would check nothing
    for name in ("sensors_api.h", "mavlink_api.h", "app_api.h", "dynamixel_api.h", "esc_api.h", "mission_api.h",
                 "sim_fast_baro.h", "sim_fast_xh430.h", "sim_fast_chips.h", "sim_fast_esc.h", "sim_fast_qmc.h"):
        assert name in SURFACES


@pytest.mark.parametrize("header", SURFACES)
def test_header_parses_and_its_cpp_includes_it(header):
    assert _functions(header), f"{header} declares no function"
    cpp = HEADERS[header].with_suffix(".cpp")
    assert cpp.is_file(), f"{header} has no {cpp.name} defining it"
    assert re.search(rf'^#include "{re.escape(header)}"', cpp.read_text(), re.M), \
        f"{cpp.name} must #include \"{header}\" so the compiler checks the definitions against it"


@pytest.mark.parametrize("header", SURFACES)
def test_every_declared_function_is_exported(library, header):
    ffi = cffi.FFI()
    ffi.cdef(fwlib.header_cdef(header))
    lib = ffi.dlopen(str(library))
    missing = []
    for name in _functions(header):
        try:
            getattr(lib, name)
        except AttributeError:
            missing.append(name)
    assert not missing, f"{header} declares functions libah_fw.so does not define: {missing}"


def test_every_hostlib_c_function_is_declared_once(library):
    nm = shutil.which("nm")
    assert nm, "binutils nm is needed to list the hostlib objects' symbols"
    declared: dict[str, list[str]] = {}
    for header in SURFACES:
        for name in _functions(header):
            declared.setdefault(name, []).append(header)
    twice = {k: v for k, v in declared.items() if len(v) > 1}
    assert not twice, f"declared by more than one header: {twice}"
    objects = [OBJ_DIR / cpp.relative_to(HOSTLIB).with_suffix(".o") for cpp in sorted(HOSTLIB.rglob("*.cpp"))]
    assert all(o.is_file() for o in objects), "`make fwlib` left hostlib objects out"
    undeclared = []
    for obj in objects:
        out = subprocess.run([nm, "-g", "--defined-only", str(obj)], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            parts = line.split()
            # unmangled global text symbols are the extern "C" functions (C++ ones start _Z)
            if len(parts) == 3 and parts[1] == "T" and not parts[2].startswith("_Z") and parts[2] not in declared:
                undeclared.append(f"{obj.stem}.cpp: {parts[2]}")
    assert not undeclared, f"extern \"C\" functions no surface header declares: {undeclared}"


# a line of C declaring one of our functions: `type name(args);` (never Python syntax)
_C_DECLARATION = re.compile(r"^\s*(?:const\s+)?\w+[\s*]+ah\w*\s*\([^()]*\)\s*;\s*$", re.M)


def test_no_python_module_keeps_a_copy_of_a_declaration():
    copies = [f"{p.relative_to(ROOT)}: {m.group(0).strip()}"
              for p in sorted(PACKAGE.rglob("*.py")) for m in _C_DECLARATION.finditer(p.read_text())]
    assert not copies, f"hand-kept C declarations (read the header with fwlib.header_cdef): {copies}"
    for p in sorted(PACKAGE.rglob("*.py")):
        for name in re.findall(r'header_cdef\(\s*"([^"]+)"', p.read_text()):
            assert name in SURFACES, f"{p.relative_to(ROOT)} reads {name}, which is not a hostlib C surface"
