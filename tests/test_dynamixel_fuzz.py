"""The firmware's Dynamixel status parser under AddressSanitizer + UBSan: 1,000,000
bytes of valid, single-bit-flipped and random status traffic (and 1,000,000 purely
random bytes) never crash or hang it, never yield a packet whose CRC was bad, and
every valid packet after garbage is found again (firmware/fuzz/dxl_status_fuzz.cpp)."""
from __future__ import annotations

import re
import subprocess

import pytest


@pytest.fixture(scope="module")
def fuzzer(make_target, repo_root):
    make_target("dxl-fuzz")
    return repo_root / "build" / "fuzz" / "dxl_status_fuzz"


def _run(fuzzer, *args: str) -> dict[str, int]:
    proc = subprocess.run([str(fuzzer), *args], capture_output=True, text=True, timeout=60)  # a hang fails here
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "runtime error" not in proc.stderr and "AddressSanitizer" not in proc.stderr
    assert proc.stdout.strip().endswith("PASS")
    return {k: int(v) for k, v in re.findall(r"(\w+) (\d+)", proc.stdout)}


@pytest.mark.parametrize("seed", ["1", "987654321"])
def test_mixed_traffic(fuzzer, seed):
    r = _run(fuzzer, "1000000", seed)
    assert r["bytes"] >= 1_000_000
    assert r["wrong"] == 0 and r["delivered"] == r["valid"] > 10_000
    assert r["corrupted"] > 5_000 and r["crc_errors"] > 5_000  # corrupted packets were framed and refused


def test_random_bytes(fuzzer):
    r = _run(fuzzer, "1000000", "42", "random")
    assert r["delivered"] == 0 and r["bytes"] == 1_000_000
