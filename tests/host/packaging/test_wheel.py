"""The wheel stands alone: `pip wheel .` builds the C core, the firmware host library
and the declarations Python reads into it, and the installed package runs its
commands from an empty folder with no checkout on the path.

The wheel is built without build isolation (the build requirements are the test
extras already installed; no index is needed) and installed into a fresh venv
whose only way to the other packages is a .pth line to this interpreter's
site-packages: a .pth file there (such as the editable install's pointer at
host/) is not read, so the checkout cannot be imported. The build reuses the
objects of build/ (those of `make fwlib`); what it packs is checked file by file.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


def run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float = 300) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))} -> {proc.returncode}\n{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}"
    return proc


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheelhouse")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(out), str(ROOT)],
        cwd=out, env=env, timeout=900)
    (whl,) = out.glob("aerohook-*.whl")
    return whl


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory) -> tuple[Path, dict[str, str]]:
    base = tmp_path_factory.mktemp("venv")
    env_dir = base / "venv"
    clean = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "AEROHOOK_FWLIB", "VIRTUAL_ENV")}
    run([sys.executable, "-m", "venv", "--without-pip", str(env_dir)], cwd=base, env=clean)
    py = env_dir / "bin" / "python"
    site = Path(run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], base,
                    clean).stdout.strip())
    # the dependencies (numpy, cffi, pymavlink, ...) as installed for this interpreter
    (site / "_aerohook_test_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps", "--no-index", str(wheel)],
        cwd=base, env=clean)
    clean["PATH"] = f"{env_dir / 'bin'}{os.pathsep}{clean.get('PATH', '')}"
    return env_dir, clean


@pytest.fixture()
def empty(tmp_path) -> Path:
    d = tmp_path / "elsewhere"
    d.mkdir()
    return d


def test_the_wheel_holds_the_libraries_the_declarations_and_the_data(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for must in ("aerohook/fw/lib/libah_fw.so", "aerohook/fw/lib/declarations.json", "aerohook/data/params.toml",
                 "aerohook/mavlink/generated/aerohook.xml", "aerohook/mavlink/generated/aerohook.py"):
        assert must in names, must
    assert any(n.startswith("aerohook/core/_core") and n.endswith(".so") for n in names)
    assert any(n.startswith("aerohook/_fastcall") and n.endswith(".so") for n in names)
    assert any(n.startswith("aerohook/vision/_vis") and n.endswith(".so") for n in names)
    assert not [n for n in names if n.endswith((".c", ".h"))]   # the extensions' sources are built, not shipped
    # every module packed is one of the sources (nothing left over in build/lib from an older layout)
    stale = [n for n in names if n.endswith(".py") and not n.startswith("aerohook/mavlink/generated/")
             and n.startswith("aerohook/") and not (ROOT / "host" / n).is_file()]
    assert not stale, stale
    # one declaration per hostlib header, whatever sub-folder the header is in
    decl = json.loads(zipfile.ZipFile(wheel).read("aerohook/fw/lib/declarations.json"))
    assert sorted(decl) == sorted(h.name for h in (ROOT / "firmware" / "hostlib").rglob("*.h"))


def test_installed_package_is_the_one_imported_and_finds_its_own_library(venv, empty):
    env_dir, env = venv
    code = ("import json, aerohook; from aerohook.fw import fwlib; from aerohook.mavlink import dialect; "
            "print(json.dumps([aerohook.__file__, str(fwlib.library_path()), str(dialect.xml_path()), "
            "len(fwlib.header_cdef('app_api.h'))]))")
    pkg, lib, xml, n = json.loads(run([str(env_dir / "bin" / "python"), "-c", code], empty, env).stdout)
    vis = run([str(env_dir / "bin" / "python"), "-c", "from aerohook.vision import _vis; print(_vis.__file__)"],
              empty, env).stdout.strip()
    for p in (pkg, lib, xml, vis):
        assert Path(p).resolve().is_relative_to(env_dir.resolve()), p
    assert n > 0


def test_help_and_params_from_an_empty_folder(venv, empty):
    env_dir, env = venv
    aerohook = str(env_dir / "bin" / "aerohook")
    out = run([aerohook, "--help"], empty, env).stdout
    for cmd in ("sim", "scenario", "params", "gcs"):
        assert cmd in out
    d = json.loads(run([aerohook, "params"], empty, env).stdout)
    raw = tomllib.loads((ROOT / "host" / "aerohook" / "data" / "params.toml").read_text())
    assert d["gravity"] == raw["gravity"]
    assert [b["mass"] for b in d["bodies"]] == [b["mass"] for b in raw["bodies"]]
    assert [t["name"] for t in d["tunable"]] == [t["name"] for t in raw["tunable"]]


def test_a_three_second_sim_and_a_thesis_scenario_from_an_empty_folder(venv, empty):
    env_dir, env = venv
    aerohook = str(env_dir / "bin" / "aerohook")
    run([aerohook, "sim", "--duration", "3", "--out", "D", "--no-gui", "--no-progress"], empty, env)
    summary = json.loads((empty / "D" / "summary.json").read_text())
    assert summary["duration_s"] == pytest.approx(3.0, abs=0.01)
    assert (empty / "D" / "flight.tlog").stat().st_size > 1000
    res = json.loads(run([aerohook, "scenario", "6.2"], empty, env).stdout)
    assert res["scenario"] == "6.2"
    # 0.1 N m on joint 1 from the hanging pose: the base yaws opposite to link 1 (reaction
    # torque, angular momentum about z conserved) and keeps its position
    out = res["outcome"]
    assert out["base_yaw_end"] * out["link1_yaw_end"] < 0
    assert out["base_position_max_dev"] < 1e-6
