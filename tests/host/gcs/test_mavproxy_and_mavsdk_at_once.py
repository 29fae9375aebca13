"""The real MAVProxy and the real MAVSDK on one vehicle at the same time, each on its
own link of the SITL binary (FlightApp on the bench: MAVProxy on the USB link, MAVSDK
on the radio link), each naming the flight mode by its own map: HEARTBEAT.custom_mode
is numbered per link (docs/gcs.md "Flight modes"), ArduCopter's numbers for MAVProxy
(which shows itself an ArduPilot-style client by its MAVFTP parameter download), PX4's
layout for MAVSDK. `mode LAND` typed in MAVProxy shows LAND in both; MAVSDK's hold()
shows LOITER in MAVProxy and HOLD in MAVSDK; neither ever shows an unnamed mode."""
from __future__ import annotations

import time

import pytest

from helpers.mav_helpers import tunables
from helpers.net import free_port
from mavproxy_console import MAVPROXY, Console
from sitl_link import sitl

mavsdk = pytest.importorskip("mavsdk")


class Bench:
    """The bench SITL runs at the wall clock: waits in wall seconds."""

    def __init__(self, port: int):
        self.port = port

    @staticmethod
    def wait(fn, seconds: float, step: float = 0.1):
        end = time.time() + seconds
        while time.time() < end:
            v = fn()
            if v:
                return v
            time.sleep(step)
        return fn()


@pytest.mark.skipif(not MAVPROXY.exists(), reason="MAVProxy not installed")
def test_both_clients_name_every_mode_at_once(make_target, tmp_path):
    make_target("sitl")
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.action.action import Action
    from mavsdk.plugins.telemetry.telemetry import Telemetry

    usb = free_port()
    with sitl(duration=120, link="radio", extra=("--usb-port", str(usb))) as radio:
        bench = Bench(usb)
        con = Console(bench, tmp_path)
        m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            assert con.until(f"Received {len(tunables())} parameters", 40), con.text()[-2500:]
            assert con.until("STABILIZE>", 5), con.text()[-2500:]
            m.add_any_connection(f"udpout://127.0.0.1:{radio}")
            system = m.first_autopilot(30.0)
            assert system is not None, "MAVSDK found no autopilot"
            tel = Telemetry(system)
            seen: list[str] = []
            tel.subscribe_flight_mode(lambda f, _: seen.append(f.name) if not seen or seen[-1] != f.name else None)
            assert bench.wait(lambda: tel.flight_mode().name == "STABILIZED", 10), tel.flight_mode().name
            mark = len(con.lines)
            con.send("mode LAND", "LAND>", retries=2)                 # DO_SET_MODE with ArduCopter's 9
            assert bench.wait(lambda: tel.flight_mode().name == "LAND", 10), tel.flight_mode().name
            Action(system).hold()                                    # DO_SET_MODE with PX4's AUTO / LOITER
            assert bench.wait(lambda: tel.flight_mode().name == "HOLD", 10), tel.flight_mode().name
            assert con.until("LOITER>", 10, mark), con.text(mark)[-2500:]
            assert seen[-2:] == ["LAND", "HOLD"] and "UNKNOWN" not in seen, seen   # every HEARTBEAT MAVSDK read
            assert "Mode(" not in con.text() and "Unknown mode" not in con.text()
        finally:
            con.close()
            m.destroy()
