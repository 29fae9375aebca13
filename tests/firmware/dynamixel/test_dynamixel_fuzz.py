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
    """Run the fuzzer, expect PASS, return its summary counters."""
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


@pytest.mark.parametrize("size,seed", [("8000000", "1"), ("3000000", "23")])
def test_a_random_crc_match_is_a_chance_frame_not_a_failure(fuzzer, size, seed):
    # these streams hold garbage whose 16-bit CRC matches by chance (p = 2^-16 per
    # framed candidate): the parser rightly delivers it; every valid packet still comes out
    r = _run(fuzzer, size, seed)
    assert r["wrong"] == 0 and r["chance"] >= 1
    assert r["delivered_valid"] + r["shadowed"] == r["valid"]
    assert r["delivered"] == r["delivered_valid"] + r["chance"]


def test_the_checker_catches_a_packet_the_stream_does_not_hold(fuzzer):
    proc = subprocess.run([str(fuzzer), "100000", "3", "forge"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and "wrong 1" in proc.stdout and proc.stdout.strip().endswith("FAIL")


@pytest.mark.parametrize("args,why", [(["100000000", "1"], "outside 1..8388096"),
                                      (["lots"], "positive integer"), (["1000", "x"], "unsigned integer"),
                                      (["1000", "1", "bogus"], "'random' or 'forge'")])
def test_a_refused_input_says_why(fuzzer, args, why):
    proc = subprocess.run([str(fuzzer), *args], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and why in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
