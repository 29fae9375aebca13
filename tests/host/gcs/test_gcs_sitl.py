"""The ground-station tools against the SITL firmware over UDP: `aerohook param`
round trips (and an out-of-range set is refused), `aerohook cmd arm/disarm` with
COMMAND_ACK, and `aerohook gcs` rendering the dashboard, logging, and surviving a
3 s link outage with the gap visible in its log."""
from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from aerohook.mavlink.tlog import read_messages

AEROHOOK = str(Path(sys.executable).parent / "aerohook")


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture()
def sitl(make_target, repo_root):
    make_target("sitl")
    port = free_port()
    proc = subprocess.Popen([str(repo_root / "build" / "sitl" / "aerohook_sitl"), "--port", str(port), "--link",
                             "usb", "--duration", "60", "--speed", "1"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    yield proc, f"udpout:127.0.0.1:{port}"
    proc.kill()
    proc.wait(timeout=10)


def cli(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([AEROHOOK, *args], capture_output=True, text=True, timeout=timeout)


def test_param_list_get_set_and_refusal(sitl, tmp_path):
    _, link = sitl
    out = cli("param", "list", "--link", link)
    assert out.returncode == 0, out.stderr
    names = {line.split()[0] for line in out.stdout.splitlines()}
    assert {"SYSID_THISMAV", "TEL_HB_HZ", "TEL_ATT_HZ"} <= names
    out = cli("param", "set", "TEL_ATT_HZ", "7.5", "--link", link)
    assert out.returncode == 0 and out.stdout.split() == ["TEL_ATT_HZ", "7.5"], out.stdout + out.stderr
    out = cli("param", "get", "TEL_ATT_HZ", "--link", link)
    assert float(out.stdout.split()[1]) == 7.5
    out = cli("param", "set", "TEL_HB_HZ", "50", "--link", link)     # max is 10 Hz
    assert out.returncode == 1 and "refused" in out.stderr
    assert float(cli("param", "get", "TEL_HB_HZ", "--link", link).stdout.split()[1]) == 1.0
    out = cli("param", "save", str(tmp_path / "p.json"), "--link", link)
    assert out.returncode == 0 and (tmp_path / "p.json").read_text().count(":") >= 20


def test_arm_and_disarm_are_acknowledged(sitl):
    _, link = sitl
    out = cli("cmd", "arm", "--link", link)
    assert out.returncode == 0 and "ACCEPTED" in out.stdout, out.stdout + out.stderr
    # the SITL's bench vehicle stands on the ground: a plain disarm is accepted
    out = cli("cmd", "disarm", "--link", link)
    assert out.returncode == 0 and "ACCEPTED" in out.stdout, out.stdout + out.stderr
    out = cli("cmd", "arm", "--link", link)
    assert out.returncode == 0 and "ACCEPTED" in out.stdout, out.stdout + out.stderr
    out = cli("cmd", "disarm", "--force", "--link", link)
    assert out.returncode == 0 and "ACCEPTED" in out.stdout, out.stdout + out.stderr


def test_mode_and_joint_target_commands(sitl):
    _, link = sitl
    out = cli("cmd", "mode", "hold", "--link", link)
    assert out.returncode == 0 and "ACCEPTED" in out.stdout, out.stdout + out.stderr
    out = cli("cmd", "joints", "30", "-45", "--link", link)
    assert out.returncode == 0 and "ACCEPTED" in out.stdout, out.stdout + out.stderr
    out = cli("cmd", "joints", "0", "170", "--link", link)         # joint 2 is limited to +-120 deg
    assert out.returncode == 1 and "ACCEPTED" not in out.stdout
    out = cli("cmd", "mode", "sideways", "--link", link)
    assert out.returncode != 0 and "unknown mode" in out.stderr
    out = cli("cmd", "goto", "1", "2", "--link", link)
    assert out.returncode != 0 and "x y z" in out.stderr


def test_no_vehicle_gives_a_clear_error():
    out = cli("param", "list", "--link", f"udpout:127.0.0.1:{free_port()}", "--timeout", "1")
    assert out.returncode == 2 and "no HEARTBEAT" in out.stderr


def test_dashboard_renders_and_survives_a_3_s_outage(sitl, tmp_path):
    proc, link = sitl
    log = tmp_path / "gcs.tlog"
    png = tmp_path / "live.png"
    # 24 s: its start-up, up to 10 s until the outage, 3 s silent, and a few seconds after
    # it (at 18 s a start-up slowed by a loaded machine left one HEARTBEAT after the outage)
    gcs = subprocess.Popen([AEROHOOK, "gcs", link, "--duration", "24", "--log", str(log), "--refresh", "2",
                            "--plot-png", str(png)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # the dashboard is up and logging (its start-up takes longer on a busy machine) ...
    deadline = time.time() + 8.0
    while time.time() < deadline and (not log.exists() or log.stat().st_size < 2000):
        time.sleep(0.1)
    time.sleep(2.0)
    proc.send_signal(signal.SIGSTOP)     # ... then the radio goes silent
    time.sleep(3.0)
    proc.send_signal(signal.SIGCONT)
    out, err = gcs.communicate(timeout=60)
    assert gcs.returncode == 0, err
    assert "CONNECTED" in out and "attitude  roll/pitch/yaw" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    stamps = [m._timestamp for m in read_messages(log, types=["HEARTBEAT"]) if m.get_srcSystem() == 1]
    gaps = [b - a for a, b in zip(stamps, stamps[1:])]
    assert max(gaps) >= 2.9, "the outage must show as a gap in the log"
    after = [t for t in stamps if t > stamps[gaps.index(max(gaps))] + 0.5]
    assert len(after) >= 3, "telemetry must resume after the outage"


def test_plot_window_without_display_says_so(monkeypatch):
    env = {k: v for k, v in __import__("os").environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    out = subprocess.run([AEROHOOK, "gcs", "udpin:127.0.0.1:0", "--plot", "--duration", "1", "--no-log"],
                         capture_output=True, text=True, env=env, timeout=60)
    assert out.returncode != 0 and "needs a display" in out.stderr
