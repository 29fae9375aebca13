"""`aerohook flash` drives the real tools' command lines; here stand-in executables
on PATH record what they are called with (PlatformIO and teensy_loader_cli are not
installable in CI), and a missing tool gives a message that says what to install."""
from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

AEROHOOK = str(Path(sys.executable).parent / "aerohook")


def recorder(bindir: Path, name: str, log: Path) -> None:
    exe = bindir / name
    exe.write_text(f"#!/bin/sh\necho \"$0 $@\" >> {log}\n")
    exe.chmod(exe.stat().st_mode | stat.S_IEXEC)


def run(env_path: str, *args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "PATH": env_path}
    return subprocess.run([AEROHOOK, "flash", *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=60)


def test_missing_platformio_says_what_to_install(tmp_path):
    out = run(str(tmp_path))
    assert out.returncode == 2 and "pip install platformio" in out.stderr


def test_platformio_upload_command_line(tmp_path, repo_root):
    log = tmp_path / "calls.txt"
    recorder(tmp_path, "pio", log)
    out = run(str(tmp_path), cwd=repo_root)
    assert out.returncode == 0, out.stderr
    call = log.read_text().split()
    assert call[1:] == ["run", "-e", "teensy40", "-t", "upload", "-d", str(repo_root)]


def test_hex_goes_to_teensy_loader_cli(tmp_path):
    log = tmp_path / "calls.txt"
    hexfile = tmp_path / "fw.hex"
    hexfile.write_text(":00000001FF\n")
    out = run(str(tmp_path), str(hexfile))
    assert out.returncode == 2 and "teensy_loader_cli" in out.stderr
    recorder(tmp_path, "teensy_loader_cli", log)
    out = run(str(tmp_path), str(hexfile))
    assert out.returncode == 0, out.stderr
    assert log.read_text().split()[1:] == ["--mcu=TEENSY40", "-w", "-v", str(hexfile)]
    assert run(str(tmp_path), str(tmp_path / "nothing.bin")).returncode == 2
