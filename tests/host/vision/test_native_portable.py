"""The compiled vision numerics are portable C99: they build warning-free with -std=c99
-pedantic on the host and for an Arm Cortex-A72 (the Raspberry Pi 4's core, here in 32-bit
mode with arm-none-eabi-gcc: no x86 intrinsics, nothing of the host's libc beyond C99's)."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

CSRC = Path(__file__).resolve().parents[3] / "host" / "aerohook" / "vision" / "csrc"
CORE = sorted(CSRC.glob("ah_vis_*.c"))
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2", "-c"]


@pytest.mark.parametrize("cc, arch", [("gcc", []),
                                      ("arm-none-eabi-gcc", ["-mcpu=cortex-a72", "-mfloat-abi=hard",
                                                             "-mfpu=neon-fp-armv8"])])
def test_the_core_builds_as_strict_c99(cc, arch, tmp_path):
    if shutil.which(cc) is None:
        pytest.skip(f"{cc} not installed")
    assert len(CORE) == 4
    for src in CORE:
        proc = subprocess.run([cc, *STRICT, *arch, str(src), "-o", str(tmp_path / (src.stem + ".o"))],
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
