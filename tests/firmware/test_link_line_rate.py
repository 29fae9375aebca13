"""The serial line rates the MAVLink node sets on its links: the APC220 radio at
RADIO_BAUD and the companion UART at COMP_BAUD, at boot and on every accepted
change (after the PARAM_VALUE echo has left at the old rate), and only rates the
radio can be set to (its configuration tool offers 1200-57600 bit/s)."""
from __future__ import annotations

import pytest

from helpers.mav_helpers import bytewise_int, D, fw, Gcs, int_from_bytewise, tunables  # noqa: F401 (fw: the fixture)

RADIO, USB, COMPANION = 0, 1, 2
APC220_RATES = [1200, 2400, 4800, 9600, 19200, 38400, 57600]


class Bench:
    def __init__(self, fw):
        self.node = fw.FwMavlink((RADIO, USB, COMPANION))
        self.gcs = Gcs()
        self.t = 0

    def run(self, seconds: float, link: int | None = None, data: bytes = b"") -> list:
        if link is not None:
            self.node.feed(link, data)
        got = []
        for _ in range(int(seconds * 1e6 / 2000)):
            self.t += 2000
            self.node.update(self.t)
            for k in range(3):
                out = self.node.take_tx(k)
                if out and k == link:
                    got += self.gcs.parse(out)
        return got

    def baud(self, link: int) -> int:
        return self.node.counters(link)["line_baud"]

    def set_int(self, name: str, value: int, link: int = USB, seconds: float = 0.02) -> list:
        frame = self.gcs.frame("param_set", 1, 1, name.encode(), bytewise_int(value, D.MAV_PARAM_TYPE_INT32),
                               D.MAV_PARAM_TYPE_INT32)
        return self.run(seconds, link, frame)


def test_the_table_lists_exactly_the_radio_rates():
    t = {e["name"]: e for e in tunables()}
    assert t["RADIO_BAUD"]["values"] == APC220_RATES and t["RADIO_BAUD"]["default"] == 9600
    assert t["COMP_BAUD"]["default"] in t["COMP_BAUD"]["values"]


def test_boot_opens_each_serial_link_at_its_parameter(fw):
    b = Bench(fw)
    assert b.baud(RADIO) == 9600            # the APC220's factory rate
    assert b.baud(COMPANION) == 921600
    assert b.baud(USB) == 0                 # USB has no line rate: never set


def test_a_new_radio_rate_is_applied_after_the_echo_has_left(fw):
    b = Bench(fw)
    msgs = b.set_int("RADIO_BAUD", 57600, link=RADIO)
    echo = [m for m in msgs if m.get_type() == "PARAM_VALUE"]
    assert echo and int_from_bytewise(echo[0].param_value, D.MAV_PARAM_TYPE_INT32) == 57600
    assert b.baud(RADIO) == 9600            # the echo goes out at the old rate first
    b.run(0.3)                              # 50 ms + 128 bytes at 9600 bit/s = 183 ms
    assert b.baud(RADIO) == 57600
    assert b.baud(COMPANION) == 921600      # the other serial link keeps its own rate
    b.set_int("COMP_BAUD", 115200)
    b.run(0.2)
    assert b.baud(COMPANION) == 115200 and b.baud(RADIO) == 57600


@pytest.mark.parametrize("bad", [10000, 115200, 0, -9600])
def test_a_rate_the_radio_cannot_do_is_refused_and_nothing_changes(fw, bad):
    b = Bench(fw)
    msgs = b.set_int("RADIO_BAUD", bad, seconds=0.4)
    echo = [m for m in msgs if m.get_type() == "PARAM_VALUE"]
    assert echo and int_from_bytewise(echo[0].param_value, D.MAV_PARAM_TYPE_INT32) == 9600
    text = " ".join(m.text for m in msgs if m.get_type() == "STATUSTEXT")
    assert "RADIO_BAUD" in text and ("allowed" in text or "range" in text)
    assert b.baud(RADIO) == 9600
    assert b.node.param("RADIO_BAUD") == 9600


def test_the_stored_rate_is_applied_after_a_reboot(fw):
    b = Bench(fw)
    b.set_int("RADIO_BAUD", 19200)
    b.run(0.3)
    assert b.baud(RADIO) == 19200
    b.node.reboot(b.t)
    assert b.node.param("RADIO_BAUD") == 19200 and b.baud(RADIO) == 19200
