"""The real MAVProxy, scripted through its console with its default parameter download
(MAVFTP first): it flies the flying SITL (`aerohook sim --idle --gcs udpin:...`, the
whole firmware in lockstep with the world, 2x the wall clock). Every parameter with
integers set and read back, `wp load` / `wp list` of a QGC WPL pick-and-place, then
two flights read by MAVProxy's own mode names (its ArduCopter map): `arm throttle`,
`mode AUTO` (the mission starts: AUTO), `mode LAND` (LAND, touchdown, DISARMED);
`arm throttle`, `takeoff 1` (GUIDED, climbs past 0.8 m), `mode LOITER` (LOITER),
`mode LAND`. A pymavlink station on the same SITL port (the router serves both) sets
the site's origin and checks the vehicle's side. Waits count simulated seconds
(flying_sitl.py)."""
from __future__ import annotations

import time

import pytest

from aerohook.mavlink import dialect as mavlink_dialect
from flying_sitl import flying_sitl
from helpers.mav_helpers import tunables
from mavproxy_console import MAVPROXY, Console

PAST_TAKEOFF = ("waypoint 2", "Mission: fly_to_pallet", "Mission: descend", "Mission: lower_hook", "Mission: carry",
                "Mission: place", "Mission: release")
WPL = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t47.3977418\t8.5455939\t488.0\t1
1\t0\t3\t22\t0\t0\t0\t0\t47.3977418\t8.5455939\t1.0\t1
2\t0\t3\t16\t0\t0\t0\t90\t47.3977418\t8.5456071\t1.0\t1
3\t0\t2\t211\t1\t1\t0\t0\t0\t0\t0\t1
4\t0\t3\t16\t0\t0\t0\t90\t47.3977508\t8.5455939\t1.2\t1
5\t0\t2\t211\t1\t0\t0\t0\t0\t0\t0\t1
6\t0\t3\t21\t0\t0\t0\t0\t47.3977418\t8.5455939\t0.0\t1
"""


@pytest.mark.skipif(not MAVPROXY.exists(), reason="MAVProxy not installed")
def test_mavproxy_flies_the_sitl_by_mode_names(make_target, tmp_path):
    make_target("fwlib")
    (tmp_path / "plan.txt").write_text(WPL)
    D = mavlink_dialect.load()
    with flying_sitl(tmp_path / "sim", duration=1200) as sim:
        port = sim.port
        gs = mavlink_dialect.connect(f"udpout:127.0.0.1:{port}", source_system=250, source_component=190)
        hb, end = None, time.time() + 40
        while hb is None and time.time() < end:        # the simulator takes a while to start
            gs.mav.heartbeat_send(6, 8, 0, 0, 0)
            hb = gs.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        assert hb is not None, "no vehicle"
        got, end = None, time.time() + 10
        while got is None and time.time() < end:
            gs.mav.set_gps_global_origin_send(1, 473977418, 85455939, 488000)
            got = gs.recv_match(type="GPS_GLOBAL_ORIGIN", blocking=True, timeout=1.0)
        assert got is not None and got.latitude == 473977418
        # the USB link's 100 Hz logging streams at 10 Hz: MAVProxy parses every message in
        # Python, and at 100 Hz it spent most of this test's CPU on them
        echo, end = None, time.time() + 10
        while echo is None and time.time() < end:
            gs.mav.param_set_send(1, 1, b"TEL_USB_HZ", 10.0, D.MAV_PARAM_TYPE_REAL32)
            echo = gs.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0,
                                 condition="PARAM_VALUE.param_id == 'TEL_USB_HZ'")
        assert echo is not None and echo.param_value == 10.0
        con = Console(sim, tmp_path)
        try:
            t0 = time.time()
            assert con.until(f"Received {len(tunables())} parameters", 40), con.text()[-2500:]
            t_params = time.time() - t0
            assert con.until("STABILIZE>", 5), con.text()[-2500:]     # MANUAL, by MAVProxy's name
            assert "Mode(" not in con.text()                          # never an unnamed number
            con.set_param("UAM_FF", "2", "2.0")
            con.set_param("COMP_BAUD", "460800", "460800.0")
            # a busy machine can stall MAVProxy past the vehicle's transfer timeout: `wp load` again, as a user would
            con.send(f"wp load {tmp_path / 'plan.txt'}", "MISSION_ACK: TYPE_MISSION: ACCEPTED", retries=3)
            con.send("wp list", "Saved 7 waypoints", retries=2)
            # flight 1: the mission, by ArduCopter's AUTO
            con.send("arm throttle", "COMPONENT_ARM_DISARM: ACCEPTED", timeout=5.0, retries=6)  # pre-arm passes once the estimator converged
            mark = len(con.lines)
            con.send("mode AUTO", "AUTO>", retries=2)
            # past the take-off: any later phase's STATUSTEXT or MAVProxy's "waypoint 2" (MISSION_CURRENT);
            # UDP to a stalled MAVProxy drops datagrams, and a fast mission may be further on already
            assert con.until(PAST_TAKEOFF, 20.0, mark), con.text()[-4000:]
            mark = len(con.lines)
            con.send("mode LAND", "LAND>", retries=2)
            assert con.until("DISARMED", 40.0, mark), con.text()[-4000:]
            # flight 2: guided take-off, loiter, land
            con.send("arm throttle", "COMPONENT_ARM_DISARM: ACCEPTED", timeout=5.0, retries=3)
            con.send("takeoff 1", "GUIDED>", retries=2)

            def above(mm: int) -> bool:  # the station on the same port reads the climb
                gs.mav.heartbeat_send(6, 8, 0, 0, 0)
                m = gs.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=0.2)
                return m is not None and m.relative_alt > mm
            assert sim.wait(lambda: above(800), 15.0), "MAVProxy's take-off did not climb"
            con.send("mode LOITER", "LOITER>", retries=2)
            mark = len(con.lines)
            con.send("mode LAND", "LAND>", retries=2)
            assert con.until("DISARMED", 40.0, mark), con.text()[-4000:]
            assert "Mode(" not in con.text() and "Unknown mode" not in con.text()
            print(f"\nMAVProxy: {len(tunables())} parameters in {t_params:.1f} s; steps {con.times}")
        finally:
            con.close()
        # the vehicle's side, as an independent station on the same port reads it: the
        # integer MAVProxy set, C-cast on this link as MAVProxy reads values
        v, end = None, time.time() + 10
        while v is None and time.time() < end:
            gs.mav.param_request_read_send(1, 1, b"UAM_FF", -1)
            t_req = time.time() + 1.0
            while v is None and time.time() < t_req:
                m = gs.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.2)
                if m is not None and m.param_id == "UAM_FF":
                    v = m
        assert v is not None and v.param_type == D.MAV_PARAM_TYPE_INT32 and v.param_value == 2.0
        gs.close()
