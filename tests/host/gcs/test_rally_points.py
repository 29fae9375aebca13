"""Rally points (MAV_MISSION_TYPE_RALLY, MAV_CMD_NAV_RALLY_POINT) over the standard
mission protocol to the flying SITL (the whole firmware in lockstep with the world):
more than the store holds is NO_SPACE, an item that is no rally point UNSUPPORTED, a
NaN altitude INVALID_PARAM7; an accepted point downloads as sent; and a return to
launch from a point nearer to the rally point than to home flies to the rally point and
lands there (the nearest of home and the rally points, as PX4's RTL_TYPE 0 and
ArduPilot's rally points choose). 24 simulated seconds; the way out is
flown by offboard set-points streamed at 10 Hz."""
from __future__ import annotations

import math

import pytest

RALLY_EAST, AWAY_EAST = 1.5, 2.0  # [m]: home at 0; the vehicle is 0.5 m from the rally point, 2 m from home


def test_rtl_lands_at_the_nearest_rally_point(make_target):
    make_target("fwlib")
    from aerohook.sim.sitl import LINK_USB, Sitl, SitlConfig

    got: list = []
    ref: list = []
    s = Sitl(SitlConfig(seed=4), on_tx=lambda link, data, t_us: got.extend(
        (t_us * 1e-6, m) for m in (ref[0].gcs_rx.parse_buffer(data) or []) if link == LINK_USB and ref))
    ref.append(s)
    D, g = s.mavmod, s.gcs
    RALLY = D.MAV_MISSION_TYPE_RALLY
    ned = D.MAV_FRAME_LOCAL_NED   # x north, y east (m * 1e4), z down
    point = (ned, D.MAV_CMD_NAV_RALLY_POINT, 0, 0, 0, 0, 0, int(RALLY_EAST * 1e4), -1.0)
    plan = {  # simulated time [s] -> what the ground station sends
        0.3: g.mission_count_encode(1, 1, 5, RALLY),
        0.4: g.mission_count_encode(1, 1, 1, RALLY),
        0.5: g.mission_item_int_encode(1, 1, 0, ned, D.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0, 0, 0, -1.0, RALLY),
        0.6: g.mission_count_encode(1, 1, 1, RALLY),
        0.7: g.mission_item_int_encode(1, 1, 0, *point[:2], 0, 1, *point[2:6], point[6], point[7], math.nan, RALLY),
        0.8: g.mission_count_encode(1, 1, 1, RALLY),
        0.9: g.mission_item_int_encode(1, 1, 0, *point[:2], 0, 1, *point[2:6], *point[6:], RALLY),
        1.0: g.mission_request_list_encode(1, 1, RALLY),
        1.1: g.mission_request_int_encode(1, 1, 0, RALLY),
        1.5: g.command_long_encode(1, 1, D.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0),
        2.0: g.command_long_encode(1, 1, D.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 1.0),
        10.0: g.command_long_encode(1, 1, D.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, 0, 0, 0, 0),
    }

    def each(sim):
        now = sim.t_us * 1e-6
        for t, msg in plan.items():
            if abs(now - t) < 5e-4:
                sim.send(LINK_USB, msg.pack(g))
        if 4.0 <= now <= 9.0 and sim.t_us % 100000 == 0:  # offboard set-points streamed at 10 Hz, 0.5 m/s east
            east = min(AWAY_EAST, 0.5 * (now - 4.0))
            sim.send(LINK_USB, g.set_position_target_local_ned_encode(0, 1, 1, ned, 0x0DF8, 0.0, east, -1.0,
                                                                     0, 0, 0, 0, 0, 0, 0, 0).pack(g))

    s.run_for(24.0, each)

    def of(kind, t0=0.0, t1=1e9):
        return [m for t, m in got if m.get_type() == kind and t0 <= t < t1]

    acks = [(a.type, a.mission_type) for a in of("MISSION_ACK", 0.0, 0.95)]
    assert acks == [(D.MAV_MISSION_NO_SPACE, RALLY), (D.MAV_MISSION_UNSUPPORTED, RALLY),
                    (D.MAV_MISSION_INVALID_PARAM7, RALLY), (D.MAV_MISSION_ACCEPTED, RALLY)], acks
    count = of("MISSION_COUNT", 0.95, 1.05)
    assert [(c.count, c.mission_type) for c in count] == [(1, RALLY)]
    back = of("MISSION_ITEM_INT", 1.05, 1.2)
    assert [(i.command, i.frame, i.x, i.y, i.mission_type) for i in back] == [
        (D.MAV_CMD_NAV_RALLY_POINT, ned, 0, int(RALLY_EAST * 1e4), RALLY)]
    assert [c.result for c in of("COMMAND_ACK") if c.command == D.MAV_CMD_NAV_RETURN_TO_LAUNCH] == [
        D.MAV_RESULT_ACCEPTED]
    away = of("LOCAL_POSITION_NED", 9.5, 10.0)
    assert away and away[-1].y == pytest.approx(AWAY_EAST, abs=0.15)       # where the RTL started
    assert "RTL: above rally point, landing" in [m.text for m in of("STATUSTEXT")]
    end = of("LOCAL_POSITION_NED", 23.0)[-1]
    assert (end.x, end.y) == pytest.approx((0.0, RALLY_EAST), abs=0.2)       # landed at the rally point
    ground = of("LOCAL_POSITION_NED", 1.0, 1.4)[-1].z                       # standing, before the take-off
    assert end.z == pytest.approx(ground, abs=0.1)                          # back on its feet
    assert not of("HEARTBEAT", 23.0)[-1].base_mode & D.MAV_MODE_FLAG_SAFETY_ARMED   # touchdown disarmed
