"""The Teensy 4.0 image checks: the FlexRAM bank arithmetic of the i.MX RT1062
(16 banks of 32 KiB shared by ITCM and DTCM, imxrt1062.ld's _itcm_block_count and
_estack), and the checks CI runs on the real build/teensy/firmware.elf."""
from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass

import pytest

from aerohook.board import teensy_image
from aerohook.board.elf32 import Elf32, ElfError

KIB = 1024


@dataclass
class Sym:
    value: int
    shndx: int = 1


class FakeElf:
    """Section sizes and symbols of an image that was never linked."""

    def __init__(self, itcm, dtcm, dma=0, flash=200 * KIB, symbols=("setup", "loop", "_ZN19HardwareSerialIMXRT5beginEmt")):
        self.sizes = {".text.itcm": itcm, ".ARM.exidx": 0, ".data": dtcm // 2, ".bss": dtcm - dtcm // 2, ".bss.dma": dma}
        self.syms = {"_flashimagelen": Sym(flash), "_teensy_model_identifier": Sym(0x24, 0xFFF1)}
        self.syms.update({s: Sym(0) for s in symbols})

    def section_size(self, n):
        return self.sizes.get(n, 0)

    def symbol(self, n):
        return self.syms.get(n)

    def has_symbol(self, n):
        return n in self.syms

    def symbols_containing(self, frag):
        return [s for s in self.syms if frag in s]


def test_bank_arithmetic_follows_the_linker_script():
    r = teensy_image.memory_report(FakeElf(itcm=90 * KIB, dtcm=70 * KIB))
    assert r.itcm_banks == 3 and r.dtcm_banks == 3          # ceil(90/32), ceil(70/32)
    assert r.stack_bytes == (16 - 3) * 32 * KIB - 70 * KIB  # _estack at the top of the DTCM banks
    assert r.fits
    exact = teensy_image.memory_report(FakeElf(itcm=64 * KIB, dtcm=0))
    assert exact.itcm_banks == 2


def test_report_says_how_much_code_fits_before_the_next_bank():
    r = teensy_image.memory_report(FakeElf(itcm=90 * KIB + 512, dtcm=70 * KIB))
    assert r.itcm_margin_bytes == 96 * KIB - (90 * KIB + 512)    # 3 banks hold 96 KiB
    assert "5.5 KiB more code takes bank 4" in r.text()
    full = teensy_image.memory_report(FakeElf(itcm=64 * KIB, dtcm=0))
    assert full.itcm_margin_bytes == 0 and "0.0 KiB more code takes bank 3" in full.text()


def test_an_image_that_links_but_does_not_fit_flexram_is_refused():
    # 7 ITCM banks + 10 DTCM banks: each half fits the linker script's 512 KiB, together 17 banks
    r = teensy_image.memory_report(FakeElf(itcm=200 * KIB, dtcm=300 * KIB))
    assert not r.fits and any("FlexRAM" in p for p in r.problems())
    assert teensy_image.memory_report(FakeElf(itcm=10 * KIB, dtcm=10 * KIB, flash=2000 * KIB)).problems()
    assert teensy_image.memory_report(FakeElf(itcm=10 * KIB, dtcm=10 * KIB, dma=600 * KIB)).problems()


def test_image_checks_name_what_is_wrong():
    small_stack = FakeElf(itcm=90 * KIB, dtcm=200 * KIB)  # 13 banks - 200 KiB = 216 KiB of stack
    assert any("stack" in p for p in teensy_image.image_problems(small_stack))
    blink = FakeElf(itcm=10 * KIB, dtcm=10 * KIB, symbols=("_ZN19HardwareSerialIMXRT5beginEmt",))
    assert sum("not linked" in p for p in teensy_image.image_problems(blink)) == 2
    heap = FakeElf(itcm=10 * KIB, dtcm=10 * KIB)
    heap.syms["malloc"] = Sym(0)
    heap.syms["_Znwj"] = Sym(0)
    probs = teensy_image.image_problems(heap)
    assert any("malloc" in p for p in probs) and any("operator new" in p for p in probs)


def test_not_an_elf_is_a_clear_error(tmp_path):
    f = tmp_path / "x.elf"
    f.write_bytes(b"MZ\x90\x00" * 20)
    with pytest.raises(ElfError, match="not an ELF"):
        Elf32(f)
    out = subprocess.run([sys.executable, "-m", "aerohook.board.teensy_image", "check", str(f)],
                         capture_output=True, text=True)
    assert out.returncode == 2 and out.stderr.count("\n") == 1


def test_the_real_image_passes_and_its_report_adds_up(make_target, repo_root):
    make_target("teensy")
    elf = Elf32(repo_root / "build" / "teensy" / "firmware.elf")
    assert teensy_image.image_problems(elf) == []
    r = teensy_image.memory_report(elf)
    # the linker's own placement agrees with the report: _estack at the top of DTCM
    assert elf.symbol("_estack").value == 0x2000_0000 + (16 - r.itcm_banks) * 32 * KIB
    assert elf.symbol("_itcm_block_count").value == r.itcm_banks
    assert r.stack_bytes >= 256 * KIB
