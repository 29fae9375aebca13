"""Shared pytest fixtures.

``make_target(name)`` builds a Makefile target once per session (the firmware host
library, the SITL binary, ...) so that a bare `pytest` works as well as `make test`.

The tests mirror the source tree: tests/shared_c (the C core through Python),
tests/firmware (the firmware through its host library), tests/host/<area> (the
Python package). Helpers several folders share live in tests/helpers and are
imported as ``from helpers.mav_helpers import ...``: this folder is put on sys.path
here, whatever the import mode.
"""
from __future__ import annotations

import fcntl
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT / "tests") not in sys.path:
    sys.path.insert(0, str(ROOT / "tests"))
_built: dict[str, Path] = {}


def build(target: str) -> None:
    """Run `make -s TARGET` in the repository root (once per session and process).

    pytest-xdist workers are separate processes: a file lock makes them build one at
    a time, so two makes never write the same object (the second finds it done)."""
    if target in _built:
        return
    (ROOT / "build").mkdir(exist_ok=True)
    with open(ROOT / "build" / ".pytest-make.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        proc = subprocess.run(["make", "-s", "--no-print-directory", target], cwd=ROOT, capture_output=True,
                              text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"make {target} failed:\n{proc.stdout}\n{proc.stderr}")
    _built[target] = ROOT


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def make_target():
    return build


@pytest.fixture(scope="session")
def sitl_bin(make_target, repo_root) -> Path:
    """The standalone SITL binary (FlightApp on the host HAL), built once per session."""
    make_target("sitl")
    return repo_root / "build" / "sitl" / "aerohook_sitl"


@pytest.fixture(scope="session", autouse=True)
def _firmware_host_library():
    """The firmware host library before any test: several modules load it at import or
    in plain fixtures, and under pytest-xdist a worker may start with one of them."""
    build("fwlib")


# ---------------------------------------------------------------- CPU time per test
# AH_CPU_LOG=DIR writes, per worker, one line per test: its CPU seconds (this process
# and the children it reaped, e.g. a SITL binary or a make), set-up to teardown. On a
# shared machine wall time says little; tools/cpu_durations.py sums these per file.
_CPU_LOG = os.environ.get("AH_CPU_LOG")


def _cpu_now() -> tuple[float, float]:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime, kids.ru_utime + kids.ru_stime


if _CPU_LOG:
    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(item, nextitem):
        own0, kids0 = _cpu_now()
        wall0 = time.perf_counter()
        yield
        own1, kids1 = _cpu_now()
        worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
        Path(_CPU_LOG).mkdir(parents=True, exist_ok=True)
        with open(Path(_CPU_LOG) / f"cpu-{worker}.jsonl", "a") as out:
            out.write(json.dumps({"test": item.nodeid, "own": round(own1 - own0, 3), "children": round(kids1 - kids0, 3),
                                  "wall": round(time.perf_counter() - wall0, 3)}) + "\n")


# ---------------------------------------------------------------- pytest-xdist distribution
# `make pytest` runs `--dist loadgroup --no-loadscope-reorder`, and each worker orders
# its collection here. The tests of a file that share a fixture wider than one test
# (a module-scoped flight, a built wheel) are one unit (an xdist_group), so that
# fixture is set up once, on one worker; every other test is a unit of its own. The
# units are queued longest first by the CPU seconds tests/cpu_durations.json lists
# (tools/cpu_durations.py --write; a test it does not list counts as short), and the
# workers take the next unit as they finish one: the run ends on short units both
# workers share, not on one long file a single worker runs alone (loadfile queued
# the files with the most tests first, so a file of one long flight came last).
_SHARED_SCOPES = ("module", "class", "package")
# module fixtures that only make sure a build exists (make_target: done once per
# worker, and `make test` builds them before pytest): no reason to keep tests together
_CHEAP_SHARED = {"_fwlib", "fwlib"}
_UNLISTED_S = 0.5


def _shares_a_fixture(item: pytest.Item) -> bool:
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return False
    return any(defs and defs[-1].scope in _SHARED_SCOPES and name not in _CHEAP_SHARED
               for name, defs in info.name2fixturedefs.items())


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if "PYTEST_XDIST_WORKER" not in os.environ:
        return  # one process: the collection order as it is
    table = ROOT / "tests" / "cpu_durations.json"
    cpu = json.loads(table.read_text()) if table.exists() else {}
    unit_of: dict[str, str] = {}
    for item in items:
        path = item.nodeid.split("::")[0]
        if _shares_a_fixture(item):
            item.add_marker(pytest.mark.xdist_group(path))
            unit_of[item.nodeid] = path
        else:
            unit_of[item.nodeid] = item.nodeid
    weight: dict[str, float] = {}
    for item in items:
        unit = unit_of[item.nodeid]
        weight[unit] = weight.get(unit, 0.0) + float(cpu.get(item.nodeid, _UNLISTED_S))
    # stable: a group's tests stay in their file's order
    items.sort(key=lambda item: -weight[unit_of[item.nodeid]])
