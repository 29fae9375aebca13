"""Receive-path fuzzing of the firmware's MAVLink layer under ASan/UBSan
(firmware/fuzz/fuzz_mavlink_rx.cpp, `make fuzz-mavlink`): 1,000,000 random bytes,
truncated and bit-flipped frames, random payloads with valid CRCs — no crash, no
hang, every accepted frame re-checked with an independent CRC, resynchronisation on
the good frames that follow."""
from __future__ import annotations

import re
import subprocess


def test_fuzz_mavlink_receive_path(make_target, repo_root):
    make_target("fuzz-mavlink")
    proc = subprocess.run([str(repo_root / "build" / "fuzz" / "fuzz_mavlink_rx"), "1000000", "20261213"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "FAIL" not in proc.stdout and "runtime error" not in proc.stderr
    m = re.search(r"(\d+) frames accepted and re-checked, 0 failures", proc.stdout)
    assert m and int(m.group(1)) > 10000
    # resynchronisation: a good frame is lost only where garbage completed a frame
    # with a valid CRC by chance (1 in 65536 per false start), never otherwise
    lines = [ln for ln in proc.stdout.splitlines() if "trials" in ln]
    assert len(lines) == 6
    for line in lines:
        trials, lost, unexplained = map(int, re.search(r"(\d+) trials, (\d+) with .* (\d+) unexplained", line).groups())
        assert unexplained == 0 and lost * 100 <= trials, line
