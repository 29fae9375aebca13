"""The real MAVSDK (the `mavsdk` wheel, its C++ core unchanged) against the firmware's
MAVLink node in the stand-in SITL: connect, identity, every parameter with exact
integers, an origin set through integer parameters, position and home on the map,
the pick-and-place as a raw mission up and down, arm, take-off, in-air, land. Each
blocking call is bounded by the test's own timeout (MAVSDK's calls time out
themselves after a few seconds)."""
from __future__ import annotations

import math
import time

import pytest

from helpers.mav_helpers import tunables
from sitl_link import sitl

mavsdk = pytest.importorskip("mavsdk")

LAT0, LON0 = 473977418, 85455939


def wait_for(fn, timeout=5.0):
    end = time.time() + timeout
    while time.time() < end:
        v = fn()
        if v:
            return v
        time.sleep(0.1)
    return fn()


@pytest.fixture(scope="module")
def drone(make_target):
    make_target("sitl")
    from mavsdk import ComponentType, Configuration, Mavsdk

    with sitl(duration=55) as port:
        m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        m.add_any_connection(f"udpout://127.0.0.1:{port}")
        system = m.first_autopilot(10.0)
        assert system is not None, "MAVSDK found no autopilot"
        yield system
        m.destroy()


def test_info_and_every_parameter(drone):
    from mavsdk.plugins.info.info import Info
    from mavsdk.plugins.param.param import Param

    v = Info(drone).get_version()          # needs AUTOPILOT_VERSION
    assert (v.flight_sw_major, v.flight_sw_minor) != (0, 0)
    p = Param(drone)
    allp = p.get_all_params()
    table = {t["name"]: t for t in tunables()}
    got = {x.name: x.value for x in allp.int_params} | {x.name: x.value for x in allp.float_params}
    assert set(got) == set(table), set(table) ^ set(got)      # the UINT8 ones too
    for name, t in table.items():
        if t["type"] == "real32":
            assert got[name] == pytest.approx(t["default"], rel=1e-6), name
        else:
            assert got[name] == t["default"], name                # exact integers
    p.set_param_int("UAM_FF", 1)
    assert p.get_param_int("UAM_FF") == 1
    p.set_param_int("SIGN_RADIO", 0)                               # a UINT8 in the firmware
    assert p.get_param_int("SIGN_RADIO") == 0
    with pytest.raises(Exception):
        p.set_param_int("UAM_FF", 99)                              # out of range: refused
    assert p.get_param_int("UAM_FF") == 1
    # the local origin on Earth, set as integer parameters (degE7 exactly)
    p.set_param_int("ORIGIN_LAT_E7", LAT0)
    p.set_param_int("ORIGIN_LON_E7", LON0)
    p.set_param_float("ORIGIN_ALT_M", 488.0)
    assert p.get_param_int("ORIGIN_LAT_E7") == LAT0


def test_position_home_and_mission(drone):
    from mavsdk.plugins.mission_raw.mission_raw import MissionItem, MissionRaw
    from mavsdk.plugins.telemetry.telemetry import Telemetry

    tel = Telemetry(drone)
    pos = wait_for(lambda: (lambda q: q if math.isfinite(q.latitude_deg) else None)(tel.position()))
    assert pos is not None, "no GLOBAL_POSITION_INT"
    assert pos.latitude_deg == pytest.approx(LAT0 * 1e-7, abs=2e-7)
    assert pos.longitude_deg == pytest.approx(LON0 * 1e-7, abs=2e-7)
    assert pos.absolute_altitude_m == pytest.approx(488.0, abs=0.05)
    home = wait_for(lambda: (lambda h: h if math.isfinite(h.latitude_deg) else None)(tel.home()))
    assert home is not None and home.latitude_deg == pytest.approx(LAT0 * 1e-7, abs=2e-7)
    assert math.isfinite(tel.attitude_euler().yaw_deg)            # ATTITUDE
    assert wait_for(lambda: tel.landed_state().name == "ON_GROUND") and tel.in_air() is False
    # a pick-and-place as raw standard items (relative-altitude global frame)
    dlat = 180.0 / math.pi * 2.0 / 6378137.0                        # 2 m north, in degrees
    rel, cmd = 6, [22, 16, 211, 16, 211, 21]                       # MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    xy = [(LAT0, LON0), (LAT0 + round(dlat * 1e7), LON0), (0, 0), (LAT0, LON0 + 200), (0, 0), (LAT0, LON0)]
    p2 = [0, 0, 1, 0, 0, 0]                                        # gripper 1 = grab, 0 = release
    items = [MissionItem(seq=k, frame=2 if cmd[k] == 211 else rel, command=cmd[k], current=int(k == 0),
                         autocontinue=1, param1=1 if cmd[k] == 211 else 0, param2=p2[k],
                         x=xy[k][0], y=xy[k][1], z=[1.0, 1.0, 0, 1.2, 0, 0][k], mission_type=0)
             for k in range(6)]
    mr = MissionRaw(drone)
    mr.upload_mission(items)
    back = mr.download_mission()
    assert [(i.command, i.frame, i.x, i.y) for i in back] == [(i.command, i.frame, i.x, i.y) for i in items]
    assert [i.z for i in back] == pytest.approx([i.z for i in items])


def test_arm_takeoff_in_air_and_land(drone):
    from mavsdk.plugins.action.action import Action
    from mavsdk.plugins.telemetry.telemetry import Telemetry

    act, tel = Action(drone), Telemetry(drone)
    act.arm()
    assert wait_for(lambda: tel.armed())
    act.takeoff()                                                  # NAV_TAKEOFF: ACCEPTED
    assert wait_for(lambda: tel.in_air())                          # EXTENDED_SYS_STATE
    act.land()                                                     # NAV_LAND: ACCEPTED, mode LAND
    assert wait_for(lambda: tel.landed_state().name == "LANDING")
