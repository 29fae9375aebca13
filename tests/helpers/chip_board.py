"""A simulation board of its own for each chip-model test (capi/instance_api.h): the C++ register
models of firmware/hostlib/chips live in the board selected while a test runs, so nothing a
test does to a chip reaches another test's."""
from __future__ import annotations

import pytest

from aerohook.fw import fwlib


@pytest.fixture()
def board(make_target):
    make_target("fwlib")
    ffi, lib = fwlib.load(fwlib.header_cdef("instance_api.h"))
    h = lib.ah_sim_instance_new()
    prev = lib.ah_sim_instance_select(h)
    yield lib
    lib.ah_sim_instance_select(prev)
    lib.ah_sim_instance_free(h)


def i16_le(b: bytes, i: int) -> int:
    """The 16-bit two's-complement value at b[i] (LSB first)."""
    v = b[i] | b[i + 1] << 8
    return v - 65536 if v & 0x8000 else v


def i16_be(b: bytes, i: int) -> int:
    """The 16-bit two's-complement value at b[i] (MSB first)."""
    v = b[i] << 8 | b[i + 1]
    return v - 65536 if v & 0x8000 else v
