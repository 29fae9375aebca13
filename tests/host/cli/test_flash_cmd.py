"""`aerohook flash`: the image is checked before anything is loaded, the real tools'
command lines are used, and every way it can go wrong ends in one line saying what
to do. Stand-in executables on PATH record what they are called with
(teensy_loader_cli needs a board, PlatformIO cannot fetch its platform here).

The hex files are written here from the documented boot layout of the i.MX RT1062
(FlexSPI NOR configuration block "FCFB" at 0x60000000 with the serial-flash size at
offset 0x50, image vector table header 0x432000D1 at 0x60001000), not by the
module under test."""
from __future__ import annotations

import os
import stat
import struct
import subprocess
import sys
from pathlib import Path

AEROHOOK = str(Path(sys.executable).parent / "aerohook")


def recorder(bindir: Path, name: str, log: Path, body: str = "") -> None:
    exe = bindir / name
    exe.write_text(f"#!/bin/sh\necho \"$0 $@\" >> {log}\n{body}")
    exe.chmod(exe.stat().st_mode | stat.S_IEXEC)


def run(env_path: str, *args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "PATH": env_path}
    return subprocess.run([AEROHOOK, "flash", *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=60)


def intel_hex(blocks: dict[int, bytes]) -> str:
    """Intel HEX text: extended linear address records + 16-byte data records."""
    lines = []

    def rec(kind: int, addr: int, data: bytes) -> str:
        body = bytes([len(data), (addr >> 8) & 0xFF, addr & 0xFF, kind]) + data
        return ":" + (body + bytes([(-sum(body)) & 0xFF])).hex().upper()

    for base, data in sorted(blocks.items()):
        for off in range(0, len(data), 16):
            a = base + off
            lines.append(rec(4, 0, struct.pack(">H", a >> 16)))
            lines.append(rec(0, a & 0xFFFF, data[off:off + 16]))
    lines.append(":00000001FF")
    return "\n".join(lines) + "\n"


def teensy_like(flash_size: int = 0x0020_0000) -> str:
    fcfb = bytearray(0x60)
    struct.pack_into("<I", fcfb, 0, 0x4246_4346)      # "FCFB"
    struct.pack_into("<I", fcfb, 0x50, flash_size)    # 2 MiB: Teensy 4.0
    ivt = struct.pack("<8I", 0x4320_00D1, 0x6000_1401, 0, 0, 0x6000_1020, 0x6000_1000, 0, 0)
    return intel_hex({0x6000_0000: bytes(fcfb), 0x6000_1000: ivt, 0x6000_1400: bytes(range(64))})


def bad_checksum(text: str) -> str:
    lines = text.splitlines()
    last = lines[-2]  # the last data record: flip its checksum byte
    lines[-2] = last[:-2] + f"{(int(last[-2:], 16) ^ 0x01):02X}"
    return "\n".join(lines) + "\n"


def test_a_teensy40_hex_goes_to_teensy_loader_cli(tmp_path):
    log = tmp_path / "calls.txt"
    hexfile = tmp_path / "fw.hex"
    hexfile.write_text(teensy_like())
    out = run(str(tmp_path), str(hexfile))
    assert out.returncode == 2 and "teensy_loader_cli" in out.stderr and "apt install" in out.stderr
    recorder(tmp_path, "teensy_loader_cli", log)
    out = run(str(tmp_path), str(hexfile))
    assert out.returncode == 0, out.stderr
    assert log.read_text().split()[1:] == ["--mcu=TEENSY40", "-w", "-v", str(hexfile)]


def test_images_for_other_boards_or_corrupt_files_are_refused_and_nothing_is_loaded(tmp_path):
    log = tmp_path / "calls.txt"
    recorder(tmp_path, "teensy_loader_cli", log)
    cases = {
        "t41.hex": (teensy_like(0x0080_0000), "Teensy 4.1"),
        "avr.hex": (intel_hex({0x0000: bytes(range(32))}), "outside the Teensy 4.0 flash"),
        "nofcfb.hex": (intel_hex({0x6000_0000: bytes(0x60)}), "FCFB"),
        "badsum.hex": (bad_checksum(teensy_like()), "checksum"),
        "truncated.hex": (teensy_like().replace(":00000001FF\n", ""), "end-of-file"),
        "binary.hex": ("\x7fELF\x00\x01", "binary"),
    }
    for name, (text, why) in cases.items():
        f = tmp_path / name
        f.write_text(text)
        out = run(str(tmp_path), str(f))
        assert out.returncode == 2, (name, out.stderr)
        assert out.stderr.count("\n") == 1 and why in out.stderr, (name, out.stderr)
    assert not log.exists()
    out = run(str(tmp_path), str(tmp_path / "nothing.hex"))
    assert out.returncode == 2 and "no such file" in out.stderr


def test_no_board_within_the_wait_says_what_to_check(tmp_path):
    log = tmp_path / "calls.txt"
    recorder(tmp_path, "teensy_loader_cli", log, body="sleep 30\n")  # -w: waits for a board forever
    hexfile = tmp_path / "fw.hex"
    hexfile.write_text(teensy_like())
    out = run(f"{tmp_path}:/usr/bin:/bin", str(hexfile), "--wait", "1")
    assert out.returncode == 3
    assert "no Teensy 4.0 appeared within 1 s" in out.stderr and "program button" in out.stderr
    assert run(str(tmp_path), str(hexfile), "--wait", "0").returncode == 2


def test_pio_upload_command_line(tmp_path, repo_root):
    out = run(str(tmp_path), "--pio")
    assert out.returncode == 2 and "pip install platformio" in out.stderr
    log = tmp_path / "calls.txt"
    recorder(tmp_path, "pio", log)
    out = run(str(tmp_path), "--pio", cwd=repo_root)
    assert out.returncode == 0, out.stderr
    assert log.read_text().split()[1:] == ["run", "-e", "teensy40", "-t", "upload", "-d", str(repo_root)]


def test_without_a_hex_it_builds_with_make_teensy_then_loads(tmp_path, repo_root):
    log = tmp_path / "calls.txt"
    recorder(tmp_path, "teensy_loader_cli", log)
    # a stand-in make that "builds" the image where make teensy puts it
    project = tmp_path / "checkout"
    (project / "mk").mkdir(parents=True)
    (project / "mk" / "teensy.mk").write_text("")
    (project / "platformio.ini").write_text("")
    hexfile = project / "build" / "teensy" / "firmware.hex"
    hexfile.parent.mkdir(parents=True)
    hexfile.write_text(teensy_like())
    recorder(tmp_path, "make", log)
    out = run(str(tmp_path), "--project", str(project))
    assert out.returncode == 0, out.stderr
    calls = log.read_text().splitlines()
    assert calls[0].split()[1:] == ["-C", str(project), "teensy"]
    assert calls[1].split()[1:] == ["--mcu=TEENSY40", "-w", "-v", str(hexfile)]
    # a failing build flashes nothing
    log.unlink()
    recorder(tmp_path, "make", log, body="exit 2\n")
    out = run(str(tmp_path), "--project", str(project))
    assert out.returncode == 2 and "make teensy failed" in out.stderr
    assert len(log.read_text().splitlines()) == 1
