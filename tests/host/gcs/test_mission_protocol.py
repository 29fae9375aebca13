"""The standard mission protocol against the firmware's node (the SITL binary): a
pick-and-place planned as standard items (take-off, waypoint, gripper grab, waypoint,
gripper release, land) in a global frame goes up and comes back item for item, and
every refusal is a MISSION_ACK with the MAV_MISSION_RESULT the protocol names."""
from __future__ import annotations

import math

import pytest

from sitl_link import Station, sitl

LAT0, LON0, ALT0 = 473977418, 85455939, 488.0  # origin: degE7, degE7, m AMSL


@pytest.fixture(scope="module")
def gs(make_target):
    make_target("sitl")
    with sitl(duration=50) as port:
        st = Station(port)
        st.m.mav.set_gps_global_origin_send(1, LAT0, LON0, int(ALT0 * 1000))
        assert st.wait("GPS_GLOBAL_ORIGIN", 3.0) is not None
        yield st
        st.close()


def plan(D):
    """(command, frame, params 1-4, lat, lon, alt): pallet 2 m north, place 1.5 m east."""
    dlat = round(2.0 / 6378137.0 * 180 / math.pi * 1e7)                                   # 2 m north
    dlon = round(1.5 / (6378137.0 * math.cos(math.radians(LAT0 * 1e-7))) * 180 / math.pi * 1e7)  # 1.5 m east
    rel = D.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    return [
        (D.MAV_CMD_NAV_TAKEOFF, rel, (0, 0, 0, math.nan), LAT0, LON0, 1.0),
        (D.MAV_CMD_NAV_WAYPOINT, rel, (0, 0, 0, 90.0), LAT0 + dlat, LON0, 1.0),
        (D.MAV_CMD_DO_GRIPPER, D.MAV_FRAME_MISSION, (1, 1, 0, 0), 0, 0, 0),
        (D.MAV_CMD_NAV_WAYPOINT, rel, (0, 0, 0, 90.0), LAT0, LON0 + dlon, 1.2),
        (D.MAV_CMD_DO_GRIPPER, D.MAV_FRAME_MISSION, (1, 0, 0, 0), 0, 0, 0),
        (D.MAV_CMD_NAV_LAND, rel, (0, 0, 0, math.nan), LAT0, LON0, 0.0),
    ]


def upload(gs, items, mtype=0, item_int=True):
    D = gs.D
    gs.m.mav.mission_count_send(1, 1, len(items), mtype)
    while True:
        msg = gs.wait(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 3.0)
        assert msg is not None, "upload stalled"
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        cmd, frame, p, x, y, z = items[msg.seq]
        if item_int:
            gs.m.mav.mission_item_int_send(1, 1, msg.seq, frame, cmd, 0, 1, *p, x, y, z, mtype)
        else:
            gs.m.mav.mission_item_send(1, 1, msg.seq, frame, cmd, 0, 1, *p, x, y, z, mtype)


def test_pick_and_place_up_and_down(gs):
    D = gs.D
    items = plan(D)
    assert upload(gs, items) == D.MAV_MISSION_ACCEPTED
    gs.m.mav.mission_request_list_send(1, 1, 0)
    count = gs.wait("MISSION_COUNT", 3.0)
    assert count.count == len(items)
    for seq, (cmd, frame, p, x, y, z) in enumerate(items):
        gs.m.mav.mission_request_int_send(1, 1, seq, 0)
        it = gs.wait("MISSION_ITEM_INT", 3.0, lambda m, s=seq: m.seq == s)
        assert (it.command, it.frame, it.x, it.y) == (cmd, frame, x, y)
        assert it.z == pytest.approx(z) and it.param2 == pytest.approx(p[1])
    gs.m.mav.mission_ack_send(1, 1, 0, 0)
    cur = gs.wait("MISSION_CURRENT", 3.0)
    assert cur is not None and cur.total == len(items)


def test_refusals_are_mission_acks(gs):
    D = gs.D
    items = plan(D)
    # more items than the store holds
    gs.m.mav.mission_count_send(1, 1, 500, 0)
    assert gs.wait("MISSION_ACK", 3.0).type == D.MAV_MISSION_NO_SPACE
    # a fence holds 16 items (vertices and circles), rally points four
    for t, n in ((D.MAV_MISSION_TYPE_FENCE, 17), (D.MAV_MISSION_TYPE_RALLY, 5)):
        gs.m.mav.mission_count_send(1, 1, n, t)
        ack = gs.wait("MISSION_ACK", 3.0)
        assert (ack.type, ack.mission_type) == (D.MAV_MISSION_NO_SPACE, t)
    # a waypoint with NaN coordinates (float MISSION_ITEM)
    bad = list(items)
    cmd, frame, p, x, y, z = bad[1]
    bad[1] = (cmd, D.MAV_FRAME_GLOBAL_RELATIVE_ALT, p, math.nan, y * 1e-7, z)
    bad = [(c, D.MAV_FRAME_GLOBAL_RELATIVE_ALT if f != D.MAV_FRAME_MISSION else f, pp,
            xx * 1e-7 if isinstance(xx, int) else xx, yy * 1e-7, zz) for c, f, pp, xx, yy, zz in bad]
    assert upload(gs, bad, item_int=False) == D.MAV_MISSION_INVALID_PARAM5_X
    # NaN altitude
    nan_z = list(items)
    nan_z[3] = nan_z[3][:5] + (math.nan,)
    assert upload(gs, nan_z) == D.MAV_MISSION_INVALID_PARAM7
    # a command this vehicle does not fly, a frame it cannot use
    loiter = list(items)
    loiter[1] = (D.MAV_CMD_NAV_LOITER_TURNS,) + loiter[1][1:]
    assert upload(gs, loiter) == D.MAV_MISSION_UNSUPPORTED
    terrain = list(items)
    terrain[1] = (terrain[1][0], D.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT) + terrain[1][2:]
    assert upload(gs, terrain) == D.MAV_MISSION_UNSUPPORTED_FRAME
    # standard items that are not a pick-and-place: refused as a whole
    assert upload(gs, [items[0], items[1], items[5]]) == D.MAV_MISSION_INVALID
    # out-of-sequence item
    gs.m.mav.mission_count_send(1, 1, 6, 0)
    assert gs.wait("MISSION_REQUEST_INT", 3.0).seq == 0
    cmd, frame, p, x, y, z = items[3]
    gs.m.mav.mission_item_int_send(1, 1, 3, frame, cmd, 0, 1, *p, x, y, z, 0)
    assert gs.wait("MISSION_ACK", 3.0).type == D.MAV_MISSION_INVALID_SEQUENCE
    # the accepted mission of the other test is still there; clear it
    gs.m.mav.mission_clear_all_send(1, 1, 0)
    assert gs.wait("MISSION_ACK", 3.0).type == D.MAV_MISSION_ACCEPTED
    gs.m.mav.mission_request_list_send(1, 1, 0)
    assert gs.wait("MISSION_COUNT", 3.0).count == 0
    # a request for an item that is not there
    gs.m.mav.mission_request_int_send(1, 1, 0, 0)
    assert gs.wait("MISSION_ACK", 3.0).type == D.MAV_MISSION_INVALID_SEQUENCE
