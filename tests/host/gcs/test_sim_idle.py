"""`aerohook sim --idle`: no scripted flight, the vehicle stays on the ground disarmed
for its ground stations; `--realtime X` refuses a pace that is no positive number (exit
2, one line, nothing written)."""
from __future__ import annotations

import json
import subprocess

from flying_sitl import AEROHOOK


def test_idle_flies_no_script(make_target, tmp_path):
    make_target("fwlib")
    out = subprocess.run([AEROHOOK, "sim", "--idle", "--duration", "3", "--no-progress", "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["armed_at_s"] is None and not s["armed"]            # the default flight arms at 1 s
    assert s["hover_samples"] == 0 and s["final_position_m"][2] < 0.5   # still standing


def test_a_bad_pace_is_refused(tmp_path):
    for bad in ("0", "nan"):
        out = subprocess.run([AEROHOOK, "sim", "--realtime", bad, "--duration", "1", "--out", str(tmp_path / "o")],
                             capture_output=True, text=True, timeout=60)
        assert out.returncode == 2 and "--realtime" in out.stderr and len(out.stderr.strip().splitlines()) == 1
        assert not (tmp_path / "o").exists()
