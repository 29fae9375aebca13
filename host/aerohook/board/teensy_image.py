"""Memory report and image checks of a linked Teensy 4.0 firmware.elf.

The i.MX RT1062's 512 KiB FlexRAM is 16 banks of 32 KiB shared between ITCM (code
that runs from RAM) and DTCM (data, bss and the stack): the core's startup gives
ITCM ceil((.text.itcm + .ARM.exidx) / 32 KiB) banks and the rest to DTCM, with the
stack growing down from the top of DTCM (imxrt1062.ld: _itcm_block_count,
_estack). The linker script declares ITCM and DTCM 512 KiB each, so an image can
link and still not fit: the bank check below is the one the linker cannot make.
OCRAM (RAM2, 512 KiB) holds DMAMEM buffers and would hold a heap; the flash image
is _flashimagelen bytes of the 1,984 KiB program area.

    python -m aerohook.board.teensy_image report build/teensy/firmware.elf
    python -m aerohook.board.teensy_image check build/teensy/firmware.elf --hex build/teensy/firmware.hex
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass

from .elf32 import Elf32, ElfError
from .ihex import FLASH_PROGRAM_BYTES, HexError, read_hex, teensy40_problems

__all__ = ["MemoryReport", "memory_report", "image_problems", "main"]

KIB = 1024
BANK = 32 * KIB
FLEXRAM_BANKS = 16
OCRAM_BYTES = 512 * KIB
MIN_STACK_BYTES = 256 * KIB
# symbols the application must have linked in: with --gc-sections the core's main()
# only keeps setup()/loop() when it calls them (not the USING_MAKEFILE blink loop)
# (the core's Arduino.h declares them extern "C"; a C++ definition would be mangled)
REQUIRED = {"setup()": ("setup", "_Z5setupv"), "loop()": ("loop", "_Z4loopv")}
# the heap: no allocation after start-up, and none at all in this firmware
FORBIDDEN = {"malloc": "malloc", "_malloc_r": "_malloc_r", "operator new": "_Znwj", "operator new[]": "_Znaj",
             "calloc": "calloc", "realloc": "realloc"}


@dataclass(frozen=True)
class MemoryReport:
    flash_bytes: int
    flash_limit: int
    itcm_bytes: int
    itcm_banks: int
    dtcm_bytes: int
    dtcm_banks: int
    stack_bytes: int
    ocram_bytes: int
    ocram_limit: int

    @property
    def itcm_margin_bytes(self) -> int:
        """Code the last ITCM bank still holds: one byte more takes a bank from DTCM (the stack)."""
        return self.itcm_banks * BANK - self.itcm_bytes

    @property
    def fits(self) -> bool:
        return not self.problems()

    def problems(self) -> list[str]:
        out = []
        if self.flash_bytes > self.flash_limit:
            out.append(f"flash image {self.flash_bytes} B exceeds {self.flash_limit} B")
        if self.itcm_banks + self.dtcm_banks > FLEXRAM_BANKS:
            out.append(f"FlexRAM: {self.itcm_banks} ITCM + {self.dtcm_banks} DTCM banks of 32 KiB > {FLEXRAM_BANKS}")
        elif self.stack_bytes <= 0:
            out.append("no DTCM left for the stack")
        if self.ocram_bytes > self.ocram_limit:
            out.append(f"OCRAM {self.ocram_bytes} B exceeds {self.ocram_limit} B")
        return out

    def text(self) -> str:
        def kib(n: int) -> str:
            return f"{n / KIB:8.1f} KiB"

        return "\n".join([
            "Teensy 4.0 memory (build/teensy/firmware.elf):",
            f"  flash        {kib(self.flash_bytes)} of {kib(self.flash_limit)} ({100 * self.flash_bytes / self.flash_limit:.1f} %)",
            f"  ITCM code    {kib(self.itcm_bytes)} in {self.itcm_banks} of {FLEXRAM_BANKS} FlexRAM banks (32 KiB each; "
            f"{self.itcm_margin_bytes / KIB:.1f} KiB more code takes bank {self.itcm_banks + 1})",
            f"  DTCM data    {kib(self.dtcm_bytes)} in the other {FLEXRAM_BANKS - self.itcm_banks} banks (needs {self.dtcm_banks})",
            f"  RAM1 stack   {kib(self.stack_bytes)} left for the stack",
            f"  OCRAM (RAM2) {kib(self.ocram_bytes)} of {kib(self.ocram_limit)} (DMAMEM; no heap is used)",
        ])


def memory_report(elf: Elf32) -> MemoryReport:
    itcm = elf.section_size(".text.itcm") + elf.section_size(".ARM.exidx")
    itcm_banks = (itcm + BANK - 1) // BANK
    dtcm = elf.section_size(".data") + elf.section_size(".bss")
    dtcm_banks = (dtcm + BANK - 1) // BANK
    flash_sym = elf.symbol("_flashimagelen")
    if flash_sym is not None:
        flash = flash_sym.value
    else:  # not a PJRC-linked image: add up what is loaded from flash
        flash = sum(elf.section_size(n) for n in (".text.headers", ".text.code", ".text.progmem", ".text.itcm",
                                                  ".ARM.exidx", ".data", ".text.csf"))
    stack = (FLEXRAM_BANKS - itcm_banks) * BANK - dtcm
    return MemoryReport(flash, FLASH_PROGRAM_BYTES, itcm, itcm_banks, dtcm, dtcm_banks, stack,
                        elf.section_size(".bss.dma"), OCRAM_BYTES)


def image_problems(elf: Elf32, min_stack: int = MIN_STACK_BYTES) -> list[str]:
    """What makes this ELF unfit to fly (empty: nothing)."""
    rep = memory_report(elf)
    out = rep.problems()
    if rep.stack_bytes < min_stack:
        out.append(f"RAM1 left for the stack {rep.stack_bytes} B < {min_stack} B")
    for shown, names in REQUIRED.items():
        if not any(elf.has_symbol(n) for n in names):
            out.append(f"{shown} not linked: the core's main() does not run the application")
    if not elf.symbols_containing("19HardwareSerialIMXRT"):
        out.append("HardwareSerialIMXRT not linked: no serial port is used through the Teensy 4 class")
    for shown, name in FORBIDDEN.items():
        if elf.has_symbol(name):
            out.append(f"{shown} linked: the firmware must not use the heap")
    if elf.symbol("_teensy_model_identifier") is not None and elf.symbol("_teensy_model_identifier").value != 0x24:
        out.append("linked with a linker script for another Teensy (model identifier is not 0x24)")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m aerohook.board.teensy_image", description=__doc__.split("\n\n")[0])
    ap.add_argument("mode", choices=("report", "check"))
    ap.add_argument("elf")
    ap.add_argument("--hex", help="also check that this hex file is a Teensy 4.0 image")
    ap.add_argument("--json", action="store_true", help="print the report as one JSON object")
    ap.add_argument("--min-stack-kib", type=int, default=MIN_STACK_BYTES // KIB)
    args = ap.parse_args(argv)
    try:
        elf = Elf32(args.elf)
    except (OSError, ElfError) as exc:
        print(f"teensy image: {exc}", file=sys.stderr)
        return 2
    rep = memory_report(elf)
    if args.json:
        print(json.dumps({**asdict(rep), "fits": rep.fits}))
    else:
        print(rep.text())
    problems = rep.problems() if args.mode == "report" else image_problems(elf, args.min_stack_kib * KIB)
    if args.mode == "check" and args.hex:
        try:
            problems += [f"{args.hex}: {p}" for p in teensy40_problems(read_hex(args.hex))]
        except HexError as exc:
            problems.append(str(exc))
    for p in problems:
        print(f"teensy image: {p}", file=sys.stderr)
    if args.mode == "check" and not problems:
        print("teensy image checks passed: setup()/loop() and HardwareSerialIMXRT linked, no heap, "
              f"stack {rep.stack_bytes // KIB} KiB >= {args.min_stack_kib} KiB, Teensy 4.0 hex")
    return 1 if problems else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
