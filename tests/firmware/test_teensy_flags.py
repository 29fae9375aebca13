"""platformio.ini's [env:teensy40] builds the sources `make teensy` builds, with the
flags `make teensy` uses.

PlatformIO cannot be installed with its Teensy platform here, so its flag assembly
is replayed: the flags the teensy platform (platformio/platform-teensy,
builder/frameworks/arduino.py and boards/teensy40.json, Teensy 4 branch) puts on
every unit are listed below as that builder writes them; tools/pio_flags.py, the
post script platformio.ini names, is run against a recording stand-in of the SCons
environment; the result is compared with `make teensy-flags`."""
from __future__ import annotations

import configparser
import importlib.util
import shlex
import subprocess

import pytest

# platform-teensy, Teensy 4 (teensy40 board, default "faster" optimisation)
PIO_CCFLAGS = ["-Wall", "-ffunction-sections", "-fdata-sections", "-mthumb", "-mcpu=cortex-m7", "-nostdlib",
               "-fsingle-precision-constant", "-mfloat-abi=hard", "-mfpu=fpv5-d16", "-O2"]
PIO_CXXFLAGS = ["-fno-exceptions", "-felide-constructors", "-fno-rtti", "-std=gnu++14", "-Wno-error=narrowing",
                "-fpermissive", "-fno-threadsafe-statics"]
PIO_DEFINES = [("ARDUINO", "10805"), ("TEENSYDUINO", "159"), "CORE_TEENSY", ("F_CPU", "600000000"),
               "LAYOUT_US_ENGLISH", "USB_SERIAL", "__IMXRT1062__", "ARDUINO_TEENSY40"]
# what may differ without changing the code: the framework's version numbers, a define
# nothing of ours reads, a link-only option in the compile flags, debug information,
# and the warning level of third-party code (make silences it, PlatformIO shows it)
IGNORED = {"-DARDUINO", "-DTEENSYDUINO", "-DCORE_TEENSY", "-nostdlib", "-g"}
CORE_IGNORED = {"-Wall", "-w"}


class RecordingEnv:
    """The parts of an SCons environment tools/pio_flags.py uses (Append, ProcessUnFlags)."""

    def __init__(self, ccflags, cxxflags, defines):
        self.v = {"CCFLAGS": list(ccflags), "CFLAGS": [], "CXXFLAGS": list(cxxflags), "CPPDEFINES": list(defines)}

    def Append(self, **kw):
        for k, val in kw.items():
            self.v[k] = self.v[k] + list(val)

    def ProcessUnFlags(self, flags):
        for k in ("CCFLAGS", "CFLAGS", "CXXFLAGS"):
            self.v[k] = [f for f in self.v[k] if f not in flags]

    def flags(self, lang: str) -> set[str]:
        defs = {f"-D{d[0]}={d[1]}" if isinstance(d, tuple) else f"-D{d}" for d in self.v["CPPDEFINES"]}
        extra = self.v["CFLAGS"] if lang == "c" else self.v["CXXFLAGS"]
        return normalise(self.v["CCFLAGS"] + extra + sorted(defs))


def normalise(flags) -> set[str]:
    out = set()
    for f in flags:
        key = f.split("=", 1)[0] if f.startswith("-D") else f
        if key in IGNORED or f in IGNORED:
            continue
        out.add(f)
    return out


def last_std(flags) -> list[str]:
    return [f for f in flags if f.startswith("-std=")]


@pytest.fixture(scope="module")
def make_flags(repo_root):
    out = subprocess.run(["make", "-s", "--no-print-directory", "teensy-flags"], cwd=repo_root, capture_output=True,
                         text=True, check=True).stdout
    return {line.split(":", 1)[0]: shlex.split(line.split(":", 1)[1]) for line in out.splitlines() if ":" in line}


@pytest.fixture(scope="module")
def pio_envs(repo_root):
    spec = importlib.util.spec_from_file_location("pio_flags", repo_root / "tools" / "pio_flags.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    env = RecordingEnv(PIO_CCFLAGS, PIO_CXXFLAGS, PIO_DEFINES)
    projenv = RecordingEnv(PIO_CCFLAGS, PIO_CXXFLAGS, PIO_DEFINES)
    mod.apply(env, projenv, str(repo_root))
    return env, projenv


def test_the_ini_runs_the_flag_script_on_the_make_teensy_sources(repo_root):
    ini = configparser.ConfigParser(interpolation=None)
    ini.read(repo_root / "platformio.ini")
    t = ini["env:teensy40"]
    assert t["board"] == "teensy40" and t["framework"] == "arduino" and t["board_build.f_cpu"] == "600000000"
    assert "post:tools/pio_flags.py" in t["extra_scripts"] and "${common.extra_scripts}" in t["extra_scripts"]
    src = ini["common"]["build_src_filter"].split()
    assert src == ["-<*>", "+<shared_c/src/flight/>", "+<firmware/src/>", "+<build/gen/>"]
    assert t["build_src_filter"] == "${common.build_src_filter}"  # hal/teensy included, as in make teensy
    mk = (repo_root / "mk" / "teensy.mk").read_text()
    for part in ("firmware/src/hal/teensy/*.cpp", "$(FW_SRC)", "$(SHARED_FLIGHT_SRC)", "gen/vehicle_default.o",
                 "gen/param_table.o"):
        assert part in mk


def test_our_own_units_get_the_same_flags(make_flags, pio_envs):
    _, projenv = pio_envs
    for lang in ("c", "cxx"):
        make = make_flags[f"own_{lang}"]
        assert projenv.flags(lang) == normalise(make), lang
    # the dialect that wins (the last -std=) is the same
    assert last_std(projenv.v["CXXFLAGS"])[-1] == last_std(make_flags["own_cxx"])[-1] == "-std=gnu++17"
    assert last_std(projenv.v["CFLAGS"])[-1] == last_std(make_flags["own_c"])[-1] == "-std=c99"
    assert "-fsingle-precision-constant" not in projenv.v["CCFLAGS"]
    assert "-Werror" in projenv.v["CCFLAGS"]


def test_the_core_gets_the_same_flags_and_never_werror(make_flags, pio_envs):
    env, _ = pio_envs
    assert env.flags("cxx") - CORE_IGNORED == normalise(make_flags["core_cxx"]) - CORE_IGNORED
    assert env.flags("c") - CORE_IGNORED == normalise(make_flags["core_c"]) - CORE_IGNORED
    assert last_std(env.v["CXXFLAGS"])[-1] == "-std=gnu++17"
    assert "-Werror" not in env.v["CCFLAGS"]
    assert "-O2" not in env.v["CCFLAGS"] and "-Os" in env.v["CCFLAGS"]
