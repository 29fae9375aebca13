"""A minimal little-endian ELF32 reader: section headers and the symbol table.

Enough to size a Cortex-M image and look for symbols without binutils (the ELF
format is the System V gABI, "Object Files" chapter: header, section header table,
.symtab with its string table).
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Section", "Symbol", "Elf32", "ElfError"]


class ElfError(ValueError):
    """The file is not a little-endian 32-bit ELF object."""


@dataclass(frozen=True)
class Section:
    name: str
    type: int
    flags: int
    addr: int
    size: int


@dataclass(frozen=True)
class Symbol:
    name: str
    value: int
    size: int
    shndx: int


SHT_NOBITS = 8
SHT_SYMTAB = 2
SHF_ALLOC = 0x2


class Elf32:
    """Sections and symbols of one ELF32 file (read whole: firmware images are small)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        data = self.path.read_bytes()
        if len(data) < 52 or data[:4] != b"\x7fELF":
            raise ElfError(f"{self.path}: not an ELF file")
        if data[4] != 1 or data[5] != 1:
            raise ElfError(f"{self.path}: not a little-endian 32-bit ELF file")
        (e_shoff,) = struct.unpack_from("<I", data, 32)
        e_shentsize, e_shnum, e_shstrndx = struct.unpack_from("<HHH", data, 46)
        if e_shoff == 0 or e_shentsize != 40 or e_shoff + e_shnum * 40 > len(data):
            raise ElfError(f"{self.path}: truncated or without section headers")
        raw = [struct.unpack_from("<IIIIIIIIII", data, e_shoff + i * 40) for i in range(e_shnum)]
        strtab = raw[e_shstrndx]
        names = data[strtab[4]: strtab[4] + strtab[5]]

        def name_at(table: bytes, off: int) -> str:
            end = table.find(b"\0", off)
            return table[off: end if end >= 0 else len(table)].decode("ascii", "replace")

        self.sections = [Section(name_at(names, r[0]), r[1], r[2], r[3], r[5]) for r in raw]
        self.symbols: list[Symbol] = []
        for r in raw:
            if r[1] != SHT_SYMTAB:
                continue
            link = raw[r[6]]
            sym_names = data[link[4]: link[4] + link[5]]
            for off in range(r[4], r[4] + r[5], 16):
                st_name, st_value, st_size, _info, _other, st_shndx = struct.unpack_from("<IIIBBH", data, off)
                if st_name:
                    self.symbols.append(Symbol(name_at(sym_names, st_name), st_value, st_size, st_shndx))
        self._by_name = {s.name: s for s in self.symbols}

    def section(self, name: str) -> Section | None:
        return next((s for s in self.sections if s.name == name), None)

    def section_size(self, name: str) -> int:
        s = self.section(name)
        return s.size if s is not None else 0

    def symbol(self, name: str) -> Symbol | None:
        return self._by_name.get(name)

    def has_symbol(self, name: str) -> bool:
        """True when a symbol of that exact (mangled) name is defined."""
        s = self._by_name.get(name)
        return s is not None and s.shndx != 0

    def symbols_containing(self, fragment: str) -> list[str]:
        return sorted({s.name for s in self.symbols if fragment in s.name and s.shndx != 0})
