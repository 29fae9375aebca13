"""The real MAVSDK (the `mavsdk` wheel, its C++ core unchanged) flies the flying SITL
(`aerohook sim --idle --gcs udpin:...`: the whole firmware in lockstep with the
simulated world, paced at 2x the wall clock): connect and identity, every parameter,
position, home and attitude on the map, arm, take-off to the commanded height, HOLD,
return to launch and its landing, a pick-and-place uploaded with mission_raw and
started as MAVSDK starts missions (a mode change to Mission), land. MAVSDK's in_air and
landed state follow the flight (false / ON_GROUND before take-off and after each
touchdown, true in the air); its flight mode is checked at each step against MAVSDK's
own names and is never UNKNOWN. Waits count simulated seconds (flying_sitl.py). One
MAVSDK instance and one simulator for the module (MAVSDK's start is slow)."""
from __future__ import annotations

import math
import time

import pytest

from flying_sitl import flying_sitl
from helpers.mav_helpers import tunables

mavsdk = pytest.importorskip("mavsdk")

LAT0, LON0 = 473977418, 85455939
# PJRC's USB vendor id and the Teensy serial product id (pjrc.com / the Teensyduino usb_desc.h)
PJRC_VID, TEENSY_SERIAL_PID = 0x16C0, 0x0483


SIM: list = []  # the module's FlyingSitl: waits count its simulated seconds


def wait_for(fn, sim_s=10.0):
    return SIM[0].wait(fn, sim_s)


def retry(fn, sim_s=20.0):
    """A MAVSDK call retried until it stops raising (the vehicle is still booting)."""
    err: list = []

    def once():
        try:
            return (fn(),)
        except Exception as e:  # MAVSDK raises its own ActionError, ParamError, ...
            err[:] = [e]
            return None

    got = SIM[0].wait(once, sim_s, step=0.5)
    if got is None:
        raise err[0]
    return got[0]


@pytest.fixture(scope="module")
def vehicle(make_target, tmp_path_factory):
    make_target("fwlib")
    from mavsdk import ComponentType, Configuration, Mavsdk

    with flying_sitl(tmp_path_factory.mktemp("mavsdk") / "sim", duration=1200) as sim:
        SIM[:] = [sim]
        t0 = time.time()
        m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        m.add_any_connection(f"udpout://127.0.0.1:{sim.port}")
        system = m.first_autopilot(30.0)     # includes the simulator's own start
        assert system is not None, "MAVSDK found no autopilot"
        t1 = time.time()
        from mavsdk.plugins.info.info import Info

        version = retry(lambda: Info(system).get_version())
        t2 = time.time()
        from mavsdk.plugins.telemetry.telemetry import Telemetry

        seen: list[str] = []   # every flight mode MAVSDK reported, in order
        watch = Telemetry(system)   # kept: a plugin object unsubscribes when it goes
        watch.subscribe_flight_mode(lambda f, _: seen.append(f.name) if not seen or seen[-1] != f.name else None)
        yield system, version
        print(f"\nMAVSDK: autopilot found {t1 - t0:.2f} s after the simulator's start, info {t2 - t1:.2f} s later; "
              f"flight modes shown: {seen}; {sim.now()} simulated s in {time.time() - t0:.1f} s wall")
        assert sim.now() is not None, "the waits had no simulated clock"
        assert "UNKNOWN" not in seen
        m.destroy()


def mode(system) -> str:
    from mavsdk.plugins.telemetry.telemetry import Telemetry
    return Telemetry(system).flight_mode().name


def wait_mode(system, name: str, sim_s=10.0) -> bool:
    return bool(wait_for(lambda: mode(system) == name, sim_s))


def test_identity_and_every_parameter(vehicle):
    from mavsdk.plugins.info.info import Info
    from mavsdk.plugins.param.param import Param

    system, v = vehicle
    assert (v.flight_sw_major, v.flight_sw_minor) != (0, 0)
    product = Info(system).get_product()
    assert (product.vendor_id, product.product_id) == (PJRC_VID, TEENSY_SERIAL_PID)
    p = Param(system)
    allp = retry(lambda: p.get_all_params())
    table = {t["name"]: t for t in tunables()}
    got = {x.name: x.value for x in allp.int_params} | {x.name: x.value for x in allp.float_params}
    assert set(got) == set(table), set(table) ^ set(got)
    for name, t in table.items():
        if t["type"] == "real32":
            assert got[name] == pytest.approx(t["default"], rel=1e-6), name
        else:
            assert got[name] == t["default"], name
    p.set_param_int("UAM_FF", 1)
    assert p.get_param_int("UAM_FF") == 1
    p.set_param_int("SIGN_RADIO", 0)                     # a UINT8 in the firmware
    assert p.get_param_int("SIGN_RADIO") == 0
    with pytest.raises(Exception):
        p.set_param_int("UAM_FF", 99)                    # out of range: refused
    assert p.get_param_int("UAM_FF") == 1
    # the site on Earth (integer parameters, exact): position and home on the map
    p.set_param_int("ORIGIN_LAT_E7", LAT0)
    p.set_param_int("ORIGIN_LON_E7", LON0)
    p.set_param_float("ORIGIN_ALT_M", 488.0)
    assert p.get_param_int("ORIGIN_LAT_E7") == LAT0
    assert mode(system) == "STABILIZED"                  # MANUAL on the ground


def test_position_home_attitude_on_the_ground(vehicle):
    from mavsdk.plugins.telemetry.telemetry import Telemetry

    system, _ = vehicle
    tel = Telemetry(system)
    pos = wait_for(lambda: (lambda q: q if math.isfinite(q.latitude_deg) else None)(tel.position()))
    assert pos is not None, "no GLOBAL_POSITION_INT"
    assert pos.latitude_deg == pytest.approx(LAT0 * 1e-7, abs=1e-6)     # ~0.1 m
    assert pos.longitude_deg == pytest.approx(LON0 * 1e-7, abs=1.5e-6)
    assert 488.0 <= pos.absolute_altitude_m < 488.6     # standing at the origin's level (body above the feet)
    home = wait_for(lambda: (lambda h: h if math.isfinite(h.latitude_deg) else None)(tel.home()))
    assert home is not None and home.latitude_deg == pytest.approx(LAT0 * 1e-7, abs=1e-6)
    assert wait_for(lambda: math.isfinite(tel.attitude_euler().yaw_deg), 5.0)   # ATTITUDE
    assert wait_for(lambda: tel.landed_state().name == "ON_GROUND") and tel.in_air() is False


def test_takeoff_hold_return_and_land(vehicle):
    from mavsdk.plugins.action.action import Action
    from mavsdk.plugins.telemetry.telemetry import Telemetry

    system, _ = vehicle
    act, tel = Action(system), Telemetry(system)
    retry(act.arm, 30.0)                       # pre-arm checks pass once the estimator converged
    assert wait_for(tel.armed)
    act.takeoff()                                      # NAV_TAKEOFF: OFFBOARD to 1 m above home
    assert wait_mode(system, "OFFBOARD"), mode(system)
    assert wait_for(lambda: tel.in_air() and tel.position().relative_altitude_m > 0.8, 15.0), tel.position()
    # the commanded 1 m above home, held (the firmware's own altitude, as MAVSDK reads GLOBAL_POSITION_INT)
    assert wait_for(lambda: abs(tel.position().relative_altitude_m - 1.0) < 0.15, 10.0), tel.position()
    assert tel.landed_state().name == "IN_AIR"
    pos = tel.position()
    assert pos.latitude_deg == pytest.approx(LAT0 * 1e-7, abs=1e-6)   # within ~0.1 m of the site
    act.hold()                                         # DO_SET_MODE PX4 AUTO / LOITER
    assert wait_mode(system, "HOLD"), mode(system)
    # 1.5 m north (DO_REPOSITION, degE7 kept whole by COMMAND_INT), so the way home shows
    act.goto_location(pos.latitude_deg + math.degrees(1.5 / 6378137.0), pos.longitude_deg,
                      pos.absolute_altitude_m, float("nan"))
    assert wait_for(lambda: tel.position().latitude_deg > pos.latitude_deg + math.degrees(1.2 / 6378137.0), 15.0)
    act.return_to_launch()                             # NAV_RETURN_TO_LAUNCH: RTL, then LAND above home
    assert wait_mode(system, "RETURN_TO_LAUNCH", 5.0), mode(system)
    assert wait_mode(system, "LAND", 15.0), mode(system)
    assert wait_for(lambda: not tel.armed(), 30.0), "no touchdown disarm"
    assert wait_for(lambda: not tel.in_air() and tel.landed_state().name == "ON_GROUND", 5.0), tel.landed_state()
    assert tel.position().relative_altitude_m < 0.2
    assert tel.position().latitude_deg == pytest.approx(LAT0 * 1e-7, abs=math.degrees(0.3 / 6378137.0))  # home


def test_mission_raw_flies_and_lands(vehicle):
    from mavsdk.plugins.action.action import Action
    from mavsdk.plugins.mission_raw.mission_raw import MissionItem, MissionRaw
    from mavsdk.plugins.telemetry.telemetry import Telemetry

    system, _ = vehicle
    act, tel, mr = Action(system), Telemetry(system), MissionRaw(system)
    # a pick-and-place as standard items in the local NED frame (x north, y east,
    # metres * 1e4; z down): pallet 1 m east, place 1 m north
    ned, grip = 1, 211                                              # MAV_FRAME_LOCAL_NED, DO_GRIPPER
    # (command, frame, param1, param2, x, param4, y, z)
    rows = [(22, ned, 0, 0, 0, 0, 0, -1.0), (16, ned, 0, 0, 0, 90.0, 10000, -1.0), (grip, 2, 1, 1, 0, 0, 0, 0),
            (16, ned, 0, 0, 10000, 90.0, 0, -1.0), (grip, 2, 1, 0, 0, 0, 0, 0), (21, ned, 0, 0, 0, 0, 0, 0.0)]
    items = []
    for k, (cmd, frame, p1, p2, x, p4, y, z) in enumerate(rows):
        items.append(MissionItem(seq=k, frame=frame, command=cmd, current=int(k == 0), autocontinue=1, param1=p1,
                                 param2=p2, param3=0, param4=p4, x=int(x), y=int(y), z=z, mission_type=0))
    mr.upload_mission(items)
    back = mr.download_mission()
    assert [(i.command, i.frame, i.x, i.y) for i in back] == [(i.command, i.frame, i.x, i.y) for i in items]
    assert [i.z for i in back] == pytest.approx([i.z for i in items])
    progress: list = []
    mr.subscribe_mission_progress(lambda p, _: progress.append((p.current, p.total)))
    retry(act.arm, 30.0)
    assert wait_for(tel.armed)
    mr.start_mission()                                 # MAVSDK: DO_SET_MODE PX4 AUTO / MISSION
    assert wait_mode(system, "MISSION"), mode(system)
    # the engine takes off and flies to the pallet: MISSION_CURRENT moves past the take-off
    assert wait_for(lambda: any(c >= 1 for c, _ in progress), 20.0), progress
    assert wait_for(lambda: tel.in_air() and tel.position().relative_altitude_m > 0.5, 10.0)
    act.land()                                         # NAV_LAND overrides the mission
    assert wait_mode(system, "LAND"), mode(system)
    assert wait_for(lambda: not tel.armed(), 30.0), "no touchdown disarm"
    assert wait_for(lambda: not tel.in_air(), 5.0)
    assert abs(tel.position().relative_altitude_m) < 0.2
