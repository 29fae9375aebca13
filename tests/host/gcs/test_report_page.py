"""`aerohook report flight.tlog --out report.html` on a flown SITL log: one page with no
network reference, opened in a real headless browser (Debian's chromium): every panel
drew its lines, no script error; the data it plots is the flight's (the default flight
hovers 1 m up); bad input is a one-line error, exit 2, nothing written."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

AEROHOOK = str(Path(sys.executable).parent / "aerohook")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"]


@pytest.fixture(scope="module")
def flight(make_target, tmp_path_factory):
    make_target("fwlib")
    out = tmp_path_factory.mktemp("sim")
    r = subprocess.run([AEROHOOK, "sim", "--duration", "6", "--out", str(out), "--no-progress"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return out / "flight.tlog"


def test_report_page_renders_in_chromium(flight, tmp_path):
    page = tmp_path / "report.html"
    r = subprocess.run([AEROHOOK, "report", str(flight), "--out", str(page)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    text = page.read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", text), "the page must not fetch anything"
    if CHROMIUM is None:
        pytest.skip("chromium not installed (tools/bootstrap.sh installs it)")
    dom = subprocess.run([CHROMIUM, *FLAGS, "--dump-dom", page.as_uri()], capture_output=True, text=True, timeout=90)
    body = re.search(r"<body[^>]*>", dom.stdout).group(0)
    assert 'data-ready="1"' in body and 'data-errors="0"' in body, body
    panels = int(re.search(r'data-panels="(\d+)"', body).group(1))
    assert panels == 6  # attitude, position, joints, motors, estimator, link
    points = [int(p) for p in re.findall(r'<canvas[^>]*data-points="(\d+)"', dom.stdout)]
    assert len(points) == panels and min(points) > 50, points
    shot = tmp_path / "report.png"
    subprocess.run([CHROMIUM, *FLAGS, "--window-size=1200,1800", f"--screenshot={shot}", page.as_uri()],
                   capture_output=True, timeout=90)
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_data_is_the_flight(flight):
    from aerohook.gcs.report import extract

    d = extract(flight)
    pos = next(p for p in d["panels"] if p["title"].startswith("Position"))
    z = next(s for s in pos["series"] if s["name"] == "z")
    assert z["v"][-1] == pytest.approx(-1.0, abs=0.05)  # hovering 1 m above the start (NED z up is negative)
    assert any(e["kind"] == "arming" and e["text"] == "armed" for e in d["events"])
    assert 5.5 < d["duration_s"] < 6.5


def test_bad_input_is_refused(tmp_path):
    junk = tmp_path / "junk.tlog"
    junk.write_bytes(b"not a log at all" * 100)
    out = tmp_path / "r.html"
    for path in (junk, tmp_path / "missing.tlog"):
        r = subprocess.run([AEROHOOK, "report", str(path), "--out", str(out)], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not out.exists()
