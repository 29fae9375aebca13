"""Build the firmware host library for the wheel: libah_fw.so and the declarations
Python reads, into the aerohook package folder of a build (``setup.py`` calls it
for ``pip wheel .``).

usage: python tools/build_fwlib.py PACKAGE_DIR      (PACKAGE_DIR/fw/lib/..., PACKAGE_DIR/mavlink/...)

The same sources and flags as ``make fwlib``: firmware/src minus the Teensy HAL,
firmware/hostlib (every sub-folder) and shared_c/src (every sub-folder), plus the
files generated from the single parameter file and the dialect (the compiled-in
vehicle defaults, the MAVLink parameter table, the mavgen C headers). Objects go
where make puts them (build/fwlib/obj/...) and are rebuilt when their source or
any header is newer, so a checkout that ran ``make fwlib`` only links here; the
library itself is always linked afresh into OUT_DIR.

PACKAGE_DIR receives
  fw/lib/libah_fw.so           the library (aerohook.fw.fwlib loads it)
  fw/lib/declarations.json     header name -> cffi declarations of every
                               firmware/hostlib header, as ``fwlib.header_cdef`` gives them
  mavlink/generated/aerohook.xml, aerohook.py
                               the MAVLink dialect and its mavgen Python module
Standard library only, plus pymavlink for mavgen (a build requirement).
"""
from __future__ import annotations

import concurrent.futures
import fcntl
import json
import os
import pathlib
import shutil
import subprocess
import sys
from contextlib import contextmanager

ROOT = pathlib.Path(__file__).resolve().parent.parent
BUILD = ROOT / "build"
GEN = BUILD / "gen"
MAVLINK = BUILD / "mavlink"
OBJ = BUILD / "fwlib" / "obj"
PARAMS_TOML = ROOT / "host" / "aerohook" / "data" / "params.toml"
DIALECT_XML = ROOT / "firmware" / "mavlink" / "aerohook.xml"

CC = os.environ.get("HOST_CC", "gcc")
CXX = os.environ.get("HOST_CXX", "g++")
WARN = ["-Wall", "-Wextra", "-Werror"]
OPT = ["-O2", "-g", "-fPIC", "-flto=auto", "-fno-semantic-interposition"]  # mk/fwlib.mk FWLIB_OPT
INC = ["-Ishared_c/include", "-Ifirmware/src", f"-I{MAVLINK.relative_to(ROOT)}/c", f"-I{GEN.relative_to(ROOT)}"]
CFLAGS = ["-std=c99", "-pedantic", *WARN, *OPT, *INC]
CXXFLAGS = ["-std=c++17", "-fno-exceptions", "-fno-rtti", *WARN, *OPT, *INC]


def _rel(p: pathlib.Path) -> str:
    return str(p.relative_to(ROOT))


def sources() -> list[pathlib.Path]:
    """Every C/C++ source of the library (the list make's fwlib target compiles)."""
    fw = [p for p in (ROOT / "firmware" / "src").rglob("*.cpp") if "hal/teensy" not in _rel(p)]
    hostlib = list((ROOT / "firmware" / "hostlib").rglob("*.cpp"))
    shared = list((ROOT / "shared_c" / "src").rglob("*.c"))
    return sorted(shared) + [GEN / "vehicle_default.c", GEN / "param_table.c"] + sorted(fw) + sorted(hostlib)


GIT_H = GEN / "fw_git.h"  # changes with every commit: a dependency only of the sources that include it


def headers() -> list[pathlib.Path]:
    found: list[pathlib.Path] = []
    for d in (ROOT / "shared_c", ROOT / "firmware" / "src", ROOT / "firmware" / "hostlib", GEN, MAVLINK / "c"):
        found += d.rglob("*.h")
    return [h for h in found if h != GIT_H]


def _newer(target: pathlib.Path, deps: list[pathlib.Path]) -> bool:
    if not target.is_file():
        return True
    t = target.stat().st_mtime
    return any(d.stat().st_mtime > t for d in deps)


def _run(cmd: list[str]) -> None:
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"build_fwlib: {' '.join(cmd)}\n{proc.stdout}{proc.stderr}")


def generate() -> None:
    """The generated inputs, when missing or older than what they come from."""
    py = sys.executable
    tools = ROOT / "tools"
    if _newer(GEN / "vehicle_default.c", [PARAMS_TOML, tools / "gen_params_c.py", ROOT / "host" / "aerohook" / "vehicle_fields.py"]):
        _run([py, str(tools / "gen_params_c.py"), str(PARAMS_TOML), str(GEN / "vehicle_default.c")])
    if _newer(GEN / "param_table.c", [PARAMS_TOML, tools / "gen_param_table.py"]) or not (GEN / "param_ids.h").is_file():
        _run([py, str(tools / "gen_param_table.py"), str(PARAMS_TOML), str(GEN)])
    stamp = MAVLINK / ".stamp"
    if _newer(stamp, [DIALECT_XML, tools / "gen_mavlink.py"]):
        shutil.rmtree(MAVLINK, ignore_errors=True)
        _run([py, str(tools / "gen_mavlink.py"), str(MAVLINK)])
        stamp.touch()
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    except OSError:
        rev = ""
    text = f'#define AH_FW_GIT_HASH "{(rev or "0" * 8)[:8]}"\n'
    if not GIT_H.is_file() or GIT_H.read_text() != text:  # rewritten only when the commit changes
        GIT_H.write_text(text)


def _object(src: pathlib.Path) -> pathlib.Path:
    return OBJ / (_rel(src)[: -len(src.suffix)] + ".o")


def compile_all(jobs: int) -> list[pathlib.Path]:
    hdrs = headers()
    todo, objs = [], []
    for src in sources():
        obj = _object(src)
        objs.append(obj)
        deps = [src, *hdrs] + ([GIT_H] if GIT_H.name in src.read_text(errors="replace") else [])
        if _newer(obj, deps):
            todo.append((src, obj))

    def one(item: tuple[pathlib.Path, pathlib.Path]) -> None:
        src, obj = item
        obj.parent.mkdir(parents=True, exist_ok=True)
        flags = CFLAGS if src.suffix == ".c" else CXXFLAGS
        tmp = obj.with_suffix(f".o.tmp{os.getpid()}")
        _run([CC if src.suffix == ".c" else CXX, *flags, "-c", _rel(src), "-o", str(tmp)])
        os.replace(tmp, obj)

    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        list(pool.map(one, todo))
    return objs


def declarations() -> dict[str, str]:
    """Header name -> cffi declarations, for every firmware/hostlib header (by name:
    the folder inside hostlib does not matter to Python)."""
    sys.path.insert(0, str(ROOT / "host"))
    try:
        from aerohook.fw.fwlib import cdef_from_header, expand_includes
    finally:
        sys.path.pop(0)
    out: dict[str, str] = {}
    for h in sorted((ROOT / "firmware" / "hostlib").rglob("*.h")):
        if h.name in out:
            raise SystemExit(f"build_fwlib: two hostlib headers named {h.name}")
        out[h.name] = cdef_from_header(expand_includes(h.read_text(), ROOT / "firmware" / "src"))
    return out


@contextmanager
def _build_lock():
    """make and the tests' make write the same objects: one builder at a time."""
    BUILD.mkdir(exist_ok=True)
    with open(BUILD / ".pytest-make.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield


def build(package_dir: pathlib.Path, jobs: int | None = None) -> pathlib.Path:
    lib_dir = package_dir / "fw" / "lib"
    mav_dir = package_dir / "mavlink" / "generated"
    lib_dir.mkdir(parents=True, exist_ok=True)
    mav_dir.mkdir(parents=True, exist_ok=True)
    with _build_lock():
        GEN.mkdir(parents=True, exist_ok=True)
        generate()
        objs = compile_all(jobs or int(os.environ.get("JOBS", "2")))
        lib = lib_dir / "libah_fw.so"
        _run([CXX, *OPT, "-shared", *map(str, objs), "-lm", "-o", str(lib)])
        (lib_dir / "declarations.json").write_text(json.dumps(declarations(), indent=1, sort_keys=True))
        shutil.copy(DIALECT_XML, mav_dir / DIALECT_XML.name)
        shutil.copy(MAVLINK / "python" / "aerohook.py", mav_dir / "aerohook.py")
    return lib


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    print(build(pathlib.Path(argv[1]).resolve()))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
