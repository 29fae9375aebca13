"""Servo bring-up through the Teensy: `aerohook servo scan/setup --via-teensy` over a pty
whose far end is the lockstep SITL's USB link (the firmware's MAVLink node, its
SERIAL_CONTROL pass-through onto the simulated RS485 bus, XH430 simulators that hear
only their own rate). Two factory servos, connected one at a time, end up as IDs 1 and
2 at 4 Mbps and the firmware's chain then runs them. Safety: refused while armed,
arming refused while it runs (ESCs at the minimum pulse), the bus handed back after
5 s of silence."""
from __future__ import annotations

import os
import queue
import threading
import tty

import pytest

from aerohook.cli import main
from aerohook.sim.sitl import LINK_USB, Sitl, SitlConfig

DEAF = 9  # a Baud Rate code no rate answers to: the servo is as good as disconnected
FAST = ["--max-id", "3", "--bauds", "57600,4000000,115200"]


@pytest.fixture(scope="module", autouse=True)
def _fwlib(make_target):
    make_target("fwlib")


class SitlPty:
    """The SITL stepping in a thread; its USB link is the far end of a pty."""

    def __init__(self, sitl: Sitl) -> None:
        self.sitl = sitl
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.port = os.ttyname(self._slave)
        self.calls: queue.Queue = queue.Queue()
        self._stop = threading.Event()
        sitl.on_tx = self._tx
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _tx(self, link: int, data: bytes, _t: int) -> None:
        if link == LINK_USB:
            try:
                os.write(self._master, data)
            except BlockingIOError:
                pass  # nobody reads: a USB CDC port drops too

    def call(self, fn) -> None:
        """Runs fn(sitl) between two steps and waits for it."""
        done = threading.Event()
        self.calls.put((fn, done))
        assert done.wait(10.0)

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data = os.read(self._master, 4096)
            except (BlockingIOError, OSError):
                data = b""
            if data:
                self.sitl.send(LINK_USB, data)
            while not self.calls.empty():
                fn, done = self.calls.get()
                fn(self.sitl)
                done.set()
            self.sitl.step()

    def __enter__(self) -> "SitlPty":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(5.0)
        os.close(self._master)
        os.close(self._slave)


def texts(sitl: Sitl) -> list[str]:
    return [m.text for m in sitl.received if m.get_type() == "STATUSTEXT"]


def test_two_factory_servos_set_up_through_the_teensy(capsys) -> None:
    sitl = Sitl(SitlConfig(servo_start="factory"))
    sitl.keep_messages = True
    sitl.servos.servos[1].table[8] = DEAF  # joint-2 servo not plugged in yet
    with SitlPty(sitl) as br:
        rc = main(["servo", "scan", "--port", br.port, "--via-teensy", "--json", *FAST])
        out, err = capsys.readouterr()
        assert rc == 0, err
        assert '"dxl_id": 1' in out and '"baud": 57600' in out
        rc = main(["servo", "setup", "--port", br.port, "--via-teensy", "--id", "1", *FAST])
        out, err = capsys.readouterr()
        assert rc == 0, err
        assert "-> ID 1 at 4000000 bps" in out

        def plug_second(s: Sitl) -> None:
            s.servos.servos[1].table[8] = 1  # factory: ID 1 at 57,600 bps
        br.call(plug_second)
        rc = main(["servo", "setup", "--port", br.port, "--via-teensy", "--id", "2", "--from-baud", "57600",
                   *FAST])
        out, err = capsys.readouterr()
        assert rc == 0, err
        assert "servo ID 1 at 57600 bps -> ID 2 at 4000000 bps" in out

        def settle(s: Sitl) -> None:  # the tool has handed the bus back: the chain takes over
            s.run_for(0.5)
        br.call(settle)
    tables = [(s.id, s.get("baud_rate")) for s in sitl.servos.servos]
    assert tables == [(1, 6), (2, 6)]
    seen = texts(sitl)
    assert seen[-2:] == ["Servo pass-through off", "Servos: set up and running"]
    js = [m for m in sitl.received if m.get_type() == "AH_JOINT_STATE"][-1]
    assert (js.bus_status, js.health, js.torque_enabled) == (0, 0b11, 0b11)


def test_refused_while_armed() -> None:
    sitl = Sitl(SitlConfig())
    sitl.keep_messages = True
    sitl.run_for(1.0)
    sitl.arm()
    sitl.run_for(0.3)
    assert sitl.diag()["armed"]
    ping = bytes.fromhex("fffffd0001030001194e")
    m = sitl.gcs.serial_control_encode(101, 4 | 2 | 16, 20, 4_000_000, len(ping), list(ping.ljust(70, b"\0")))
    sitl.received.clear()
    sitl.send(LINK_USB, m.pack(sitl.gcs))
    sitl.run_for(0.2)
    assert "Servo pass-through refused: armed" in texts(sitl)
    assert not [x for x in sitl.received if x.get_type() == "SERIAL_CONTROL"]
    assert sitl.diag()["chain_phase"] == 1  # the chain kept the bus


def test_arming_refused_during_passthrough_and_bus_handed_back_after_silence() -> None:
    sitl = Sitl(SitlConfig())
    sitl.keep_messages = True
    sitl.run_for(1.0)
    ping = bytes.fromhex("fffffd0001030001194e")  # PING ID 1 (e-manual example)
    m = sitl.gcs.serial_control_encode(101, 4 | 2 | 16, 5, 4_000_000, len(ping), list(ping.ljust(70, b"\0")))
    sitl.send(LINK_USB, m.pack(sitl.gcs))
    sitl.run_for(0.05)
    replies = [x for x in sitl.received if x.get_type() == "SERIAL_CONTROL"]
    assert len(replies) == 1 and replies[0].flags & 1
    assert bytes(replies[0].data[:replies[0].count])[:9] == bytes.fromhex("fffffd0001070055 00".replace(" ", ""))
    sitl.arm()
    sitl.run_for(0.3)
    d = sitl.diag()
    assert not d["armed"] and "Arming denied: servo pass-through active" in texts(sitl)
    assert list(d["pulse_us"]) == [1000.0] * 4  # ESCs at the minimum pulse
    js = [x for x in sitl.received if x.get_type() == "AH_JOINT_STATE"][-1]
    assert (js.bus_status, js.health, js.torque_enabled) == (5, 0, 0)  # AH_SERVO_BUS_PASSTHROUGH: chain let go
    sitl.received.clear()
    sitl.run_for(5.2)
    assert texts(sitl)[:2] == ["Servo pass-through off", "Servos: set up and running"]
    js = [x for x in sitl.received if x.get_type() == "AH_JOINT_STATE"][-1]
    assert (js.bus_status, js.health) == (0, 0b11)


def test_not_a_teensy(capsys, tmp_path) -> None:
    rc = main(["servo", "scan", "--port", str(tmp_path / "ttyACM7"), "--via-teensy"])
    _, err = capsys.readouterr()
    assert rc == 2 and err.count("\n") == 1 and "cannot open" in err
