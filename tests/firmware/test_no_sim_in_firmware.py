"""No simulation code reaches the firmware image.

shared_c/src/sim (plant, world, contact, sensor models, rng) runs on the host only;
the Teensy image links shared_c/src/flight. tools/check_sim_symbols.py lists the
global symbols the sim objects define and fails when the image defines any of them.
The check is shown to fail on an image that does link a sim object (built here with
the host compiler and with arm-none-eabi-gcc), and to pass on build/teensy/firmware.elf.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CHECK = ROOT / "tools" / "check_sim_symbols.py"
SIM_SRC = sorted((ROOT / "shared_c" / "src" / "sim").rglob("*.c"))
FLIGHT_SRC = sorted((ROOT / "shared_c" / "src" / "flight").rglob("*.c"))

# a main that uses the flight half only, and one that also calls the simulation's rng
MAIN_FLIGHT = """#include "aerohook/ah_math.h"
int main(void) { double v[3] = {1.0, 2.0, 2.0}; return ah_v3_norm(v) > 2.9 ? 0 : 1; }
"""
MAIN_SIM = """#include "aerohook/ah_math.h"
#include "aerohook/ah_rng.h"
int main(void) { ah_rng_t r; double v[3] = {1.0, 2.0, 2.0}; ah_rng_seed(&r, 7u);
                 return ah_v3_norm(v) + ah_rng_uniform(&r) > 2.9 ? 0 : 1; }
"""

TOOLCHAINS = {
    "host": ("gcc", "nm", []),
    "cortex-m7": ("arm-none-eabi-gcc", "arm-none-eabi-nm",
                  ["-mcpu=cortex-m7", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv5-d16", "--specs=nosys.specs"]),
}


def run_check(nm: str, image: Path, objects: list[Path]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(CHECK), "--nm", nm, str(image), *map(str, objects)],
                          capture_output=True, text=True)


def compile_objects(cc: str, flags: list[str], sources: list[Path], out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    objs = []
    for src in sources:
        obj = out / (src.stem + ".o")
        subprocess.run([cc, "-std=c99", "-O1", "-ffunction-sections", "-fdata-sections", *flags,
                        "-I", str(ROOT / "shared_c" / "include"), "-c", str(src), "-o", str(obj)], check=True)
        objs.append(obj)
    return objs


def link(cc: str, flags: list[str], main: str, objects: list[Path], out: Path) -> Path:
    src = out.with_suffix(".c")
    src.write_text(main)
    subprocess.run([cc, "-std=c99", "-O1", *flags, "-I", str(ROOT / "shared_c" / "include"), str(src),
                    *map(str, objects), "-Wl,--gc-sections", "-lm", "-o", str(out)], check=True)
    return out


@pytest.mark.parametrize("chain", sorted(TOOLCHAINS))
def test_check_fails_when_a_sim_object_is_linked(chain, tmp_path):
    cc, nm, flags = TOOLCHAINS[chain]
    if shutil.which(cc) is None:
        pytest.skip(f"{cc} not installed")
    sim_objs = compile_objects(cc, flags, SIM_SRC, tmp_path / "sim")
    math_obj = compile_objects(cc, flags, [p for p in FLIGHT_SRC if p.name == "ah_math.c"], tmp_path / "flight")
    rng_obj = [o for o in sim_objs if o.name == "ah_rng.o"]

    clean = link(cc, flags, MAIN_FLIGHT, math_obj, tmp_path / "clean.elf")
    ok = run_check(nm, clean, sim_objs)
    assert ok.returncode == 0, ok.stdout + ok.stderr

    dirty = link(cc, flags, MAIN_SIM, math_obj + rng_obj, tmp_path / "dirty.elf")
    bad = run_check(nm, dirty, sim_objs)
    assert bad.returncode == 1, bad.stdout + bad.stderr
    assert "ah_rng_seed" in bad.stdout and "ah_rng_uniform" in bad.stdout
    assert "ah_rng.o" in bad.stdout
    # only what was linked is reported: nothing of the plant or the world
    assert "ah_plant_" not in bad.stdout and "ah_world_" not in bad.stdout


def test_check_refuses_bad_input(tmp_path):
    missing = run_check("nm", tmp_path / "none.elf", [tmp_path / "none.o"])
    assert missing.returncode == 2 and "no such file" in missing.stderr
    # an object that defines nothing would make the check pass vacuously
    empty_src = tmp_path / "empty.c"
    empty_src.write_text("typedef int nothing_here;\n")
    empty = tmp_path / "empty.o"
    subprocess.run(["gcc", "-c", str(empty_src), "-o", str(empty)], check=True)
    vacuous = run_check("nm", empty, [empty])
    assert vacuous.returncode == 2 and "nothing to check" in vacuous.stderr


def test_teensy_image_links_no_sim_symbol(make_target, repo_root):
    """The real image: `make teensy-sim-check` (part of teensy-check) compiles the sim
    objects with the image's flags and runs the check."""
    make_target("teensy-sim-check")
    tny = repo_root / "build" / "teensy"
    sim_objs = sorted((tny / "own" / "shared_c" / "src" / "sim").glob("*.o"))
    assert {o.stem for o in sim_objs} == {p.stem for p in SIM_SRC}
    res = run_check("arm-none-eabi-nm", tny / "firmware.elf", sim_objs)
    assert res.returncode == 0, res.stdout + res.stderr
    # the image does hold the flight half (the check compares against a real image)
    nm = subprocess.run(["arm-none-eabi-nm", "--defined-only", "-g", str(tny / "firmware.elf")],
                        capture_output=True, text=True, check=True).stdout
    assert " ah_est_time_update" in nm and " ah_uam_step" in nm
