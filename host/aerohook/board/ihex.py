"""Intel HEX reading and the "is this a Teensy 4.0 image" test.

Intel HEX records (`:LLAAAATT<data>CC`, types 00 data, 01 end, 02/04 extended
segment/linear address, 03/05 start address) are checked for their checksum; a
file that fails any check raises :class:`HexError` with the line number.

A Teensy 4.0 image (PJRC core, bootdata.c and imxrt1062.ld) starts at the FlexSPI
flash base 0x60000000 with the FlexSPI NOR configuration block (tag "FCFB",
i.MX RT1060 reference manual 9.6.3.1), whose serial-flash size field at offset
0x50 is 2 MiB on the Teensy 4.0 (8 MiB on the 4.1, 16 MiB on the MicroMod), and
carries the image vector table at 0x60001000 (header 0x432000D1, RM 9.7.1.1). All
of it must lie within the 1,984 KiB the linker script gives the program.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

__all__ = ["HexError", "HexImage", "read_hex", "teensy40_problems", "FLASH_BASE", "FLASH_PROGRAM_BYTES"]

FLASH_BASE = 0x6000_0000
FLASH_PROGRAM_BYTES = 1984 * 1024
FCFB_TAG = 0x4246_4346  # "FCFB" little-endian
IVT_HEADER = 0x4320_00D1
SFLASH_SIZE_BY_BOARD = {0x0020_0000: "Teensy 4.0", 0x0080_0000: "Teensy 4.1", 0x0100_0000: "Teensy MicroMod"}


class HexError(ValueError):
    """A malformed Intel HEX file."""


@dataclass
class HexImage:
    """Bytes by absolute address (sparse) and the start address record, if any."""

    data: dict[int, int]
    start: int | None

    @property
    def lo(self) -> int:
        return min(self.data) if self.data else 0

    @property
    def hi(self) -> int:
        """One past the highest address written."""
        return max(self.data) + 1 if self.data else 0

    def word(self, addr: int) -> int | None:
        try:
            return struct.unpack("<I", bytes(self.data[addr + i] for i in range(4)))[0]
        except KeyError:
            return None


def read_hex(path: str | Path) -> HexImage:
    p = Path(path)
    try:
        text = p.read_bytes()
    except OSError as exc:
        raise HexError(f"{p}: {exc.strerror or exc}") from None
    if b"\0" in text[:4096]:
        raise HexError(f"{p}: binary file, not Intel HEX")
    data: dict[int, int] = {}
    base = 0
    start: int | None = None
    ended = False
    lines = text.decode("ascii", "replace").splitlines()
    for no, raw in enumerate(lines, 1):
        line = raw.strip()
        if not line:
            continue
        if ended:
            raise HexError(f"{p}:{no}: data after the end-of-file record")
        if not line.startswith(":") or len(line) < 11 or (len(line) - 1) % 2:
            raise HexError(f"{p}:{no}: not an Intel HEX record")
        try:
            rec = bytes.fromhex(line[1:])
        except ValueError:
            raise HexError(f"{p}:{no}: not hexadecimal") from None
        n, addr, kind = rec[0], (rec[1] << 8) | rec[2], rec[3]
        if len(rec) != n + 5:
            raise HexError(f"{p}:{no}: length field {n} does not match the record")
        if sum(rec) & 0xFF:
            raise HexError(f"{p}:{no}: checksum error")
        payload = rec[4:4 + n]
        if kind == 0:
            for i, b in enumerate(payload):
                data[base + addr + i] = b
        elif kind == 1:
            ended = True
        elif kind == 2 and n == 2:
            base = ((payload[0] << 8) | payload[1]) << 4
        elif kind == 4 and n == 2:
            base = ((payload[0] << 8) | payload[1]) << 16
        elif kind in (3, 5) and n == 4:
            start = struct.unpack(">I", payload)[0]
        else:
            raise HexError(f"{p}:{no}: unknown record type {kind:02X}")
    if not ended:
        raise HexError(f"{p}: no end-of-file record (truncated?)")
    if not data:
        raise HexError(f"{p}: no data records")
    return HexImage(data, start)


def teensy40_problems(img: HexImage) -> list[str]:
    """Why this image is not a Teensy 4.0 program (empty list: it is one)."""
    problems: list[str] = []
    if img.lo < FLASH_BASE or img.hi > FLASH_BASE + FLASH_PROGRAM_BYTES:
        problems.append(f"data at 0x{img.lo:08X}..0x{img.hi - 1:08X} lies outside the Teensy 4.0 flash "
                        f"(0x{FLASH_BASE:08X}, {FLASH_PROGRAM_BYTES // 1024} KiB)")
    tag = img.word(FLASH_BASE)
    if tag != FCFB_TAG:
        problems.append("no FlexSPI configuration block (FCFB) at 0x60000000: not an i.MX RT1062 boot image")
    else:
        size = img.word(FLASH_BASE + 0x50)
        board = SFLASH_SIZE_BY_BOARD.get(size or 0)
        if board != "Teensy 4.0":
            problems.append(f"built for {board or 'an unknown board'} (flash size field 0x{(size or 0):08X}), "
                            "not a Teensy 4.0 (2 MiB)")
    if img.word(FLASH_BASE + 0x1000) != IVT_HEADER:
        problems.append("no image vector table at 0x60001000")
    return problems
