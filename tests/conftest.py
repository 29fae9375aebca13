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
import subprocess
import sys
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


@pytest.fixture(scope="session", autouse=True)
def _firmware_host_library():
    """The firmware host library before any test: several modules load it at import or
    in plain fixtures, and under pytest-xdist a worker may start with one of them."""
    build("fwlib")
