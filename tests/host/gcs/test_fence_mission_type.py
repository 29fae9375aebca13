"""Fences (MAV_MISSION_TYPE_FENCE, PX4's polygon and circle fence items) over the
standard mission protocol to the flying SITL (the whole firmware in lockstep with the
world): more items than the store holds is NO_SPACE, an item that is no fence item
UNSUPPORTED, a polygon of two vertices or with inconsistent vertex counts
INVALID_PARAM1, a NaN latitude INVALID_PARAM5_X, a body frame UNSUPPORTED_FRAME; the
accepted fence (global frame: an inclusion rectangle and an exclusion circle about the
origin) downloads as sent. Then, in the air, an offboard target and a DO_REPOSITION
outside the rectangle are refused with the reason, and a gust that pushes the vehicle
across the rectangle's east edge makes it hold, then land (the geofence failsafe, as
for the GF_ cylinder). 18 simulated seconds."""
from __future__ import annotations

import math

import pytest

from aerohook.gcs.modes import ah_mode
from aerohook.sim.world import Wind

LAT0, LON0 = 473977420, 85455940            # degE7: the origin
R = 6378137.0                               # [m] the WGS-84 sphere the local tangent plane uses
EDGE_E = 1.0                                # [m] the rectangle's east edge
HOVER_E = 0.9                               # [m] where the vehicle hovers, inside


def latlon(north: float, east: float) -> tuple[int, int]:
    """degE7 of a point (north, east) [m] from the origin (spherical small-offset formula)."""
    lat = LAT0 + math.degrees(north / R) * 1e7
    lon = LON0 + math.degrees(east / (R * math.cos(math.radians(LAT0 * 1e-7)))) * 1e7
    return round(lat), round(lon)


def test_fence_upload_download_refusals_and_crossing(make_target):
    make_target("fwlib")
    from aerohook.sim.sitl import LINK_USB, Sitl, SitlConfig

    got: list = []
    ref: list = []
    wind = Wind(gust_amp_W=(16.0, 0.0, 0.0), gust_start=9.0, gust_duration=3.0)   # {W} ENU: towards east
    s = Sitl(SitlConfig(seed=5, wind=wind), on_tx=lambda link, data, t_us: got.extend(
        (t_us * 1e-6, m) for m in (ref[0].gcs_rx.parse_buffer(data) or []) if link == LINK_USB and ref))
    ref.append(s)
    D, g = s.mavmod, s.gcs
    FENCE = D.MAV_MISSION_TYPE_FENCE
    GI = D.MAV_FRAME_GLOBAL_INT
    VIN, VEX = D.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, D.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    CEX = D.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
    rect = [(-3.0, -3.0), (3.0, -3.0), (3.0, EDGE_E), (-3.0, EDGE_E)]         # (north, east)
    fence = [(GI, VIN, 4.0, *latlon(n, e)) for n, e in rect] + [(GI, CEX, 0.5, *latlon(2.0, -2.0))]

    def item(seq, frame, cmd, p1, x, y, z=0.0):
        return g.mission_item_int_encode(1, 1, seq, frame, cmd, 0, 1, p1, 0, 0, 0, x, y, z, FENCE)

    def upload(t0, items):
        return {t0: g.mission_count_encode(1, 1, len(items), FENCE),
                **{t0 + 0.02 * (k + 1): it for k, it in enumerate(items)}}

    two = [item(k, *fence[k][:2], 2.0, *fence[k][3:]) for k in range(2)]
    mixed = [item(0, *fence[0]), item(1, GI, VIN, 5.0, *fence[1][3:])]
    plan = {0.1: g.set_gps_global_origin_encode(1, LAT0, LON0, 400000, 0),
            0.3: g.mission_count_encode(1, 1, 17, FENCE),
            **upload(0.4, [item(0, GI, D.MAV_CMD_NAV_WAYPOINT, 0.0, *fence[0][3:])]),
            **upload(0.5, two[:1] + [two[1]]),
            **upload(0.6, mixed),
            0.70: g.mission_count_encode(1, 1, 1, FENCE),
            0.72: g.mission_item_encode(1, 1, 0, GI, CEX, 0, 1, 1.0, 0, 0, 0, math.nan, 8.5, 0.0, FENCE),
            **upload(0.8, [item(0, D.MAV_FRAME_BODY_FRD, CEX, 1.0, 0, 0)]),
            **upload(0.9, [item(k, *f) for k, f in enumerate(fence)]),
            1.1: g.mission_request_list_encode(1, 1, FENCE),
            **{1.2 + 0.02 * k: g.mission_request_int_encode(1, 1, k, FENCE) for k in range(len(fence))},
            1.5: g.command_long_encode(1, 1, D.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0),
            2.0: g.command_long_encode(1, 1, D.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 1.0),
            6.0: g.command_int_encode(1, 1, GI, D.MAV_CMD_DO_REPOSITION, 0, 0, -1, 1, 0, math.nan,
                                      *latlon(0.0, EDGE_E + 0.5), math.nan)}
    ned = D.MAV_FRAME_LOCAL_NED

    def each(sim):
        now = sim.t_us * 1e-6
        for t, msg in plan.items():
            if abs(now - t) < 5e-4:
                sim.send(LINK_USB, msg.pack(g))
        if 4.0 <= now <= 12.0 and sim.t_us % 100000 == 0:  # offboard position targets at 10 Hz
            east = EDGE_E + 0.5 if abs(now - 5.0) < 1e-3 else HOVER_E     # one target outside, at 5 s
            sim.send(LINK_USB, g.set_position_target_local_ned_encode(0, 1, 1, ned, 0x0DF8, 0.0, east, -1.0,
                                                                     0, 0, 0, 0, 0, 0, 0, 0).pack(g))

    s.run_for(18.0, each)

    def of(kind, t0=0.0, t1=1e9):
        return [m for t, m in got if m.get_type() == kind and t0 <= t < t1]

    # (the items sent after a refusal, blindly here, are DENIED: that upload has ended)
    acks = [(a.type, a.mission_type) for a in of("MISSION_ACK", 0.0, 1.05) if a.type != D.MAV_MISSION_DENIED]
    assert acks == [(r, FENCE) for r in (D.MAV_MISSION_NO_SPACE, D.MAV_MISSION_UNSUPPORTED,
                                         D.MAV_MISSION_INVALID_PARAM1, D.MAV_MISSION_INVALID_PARAM1,
                                         D.MAV_MISSION_INVALID_PARAM5_X, D.MAV_MISSION_UNSUPPORTED_FRAME,
                                         D.MAV_MISSION_ACCEPTED)], acks
    assert [(c.count, c.mission_type) for c in of("MISSION_COUNT", 1.05, 1.15)] == [(len(fence), FENCE)]
    back = of("MISSION_ITEM_INT", 1.15, 1.45)
    assert [(i.seq, i.frame, i.command, i.param1, i.x, i.y, i.mission_type) for i in back] == [
        (k, *f, FENCE) for k, f in enumerate(fence)]
    texts = [(t, m.text) for t, m in got if m.get_type() == "STATUSTEXT"]
    assert any(4.9 < t < 5.2 and x == "Setpoint refused: outside the uploaded fence" for t, x in texts), texts
    assert [c.result for c in of("COMMAND_ACK") if c.command == D.MAV_CMD_DO_REPOSITION] == [D.MAV_RESULT_DENIED]
    before = of("LOCAL_POSITION_NED", 8.5, 9.0)
    assert before and before[-1].y == pytest.approx(HOVER_E, abs=0.15)     # the refused targets were not flown
    breach = [t for t, x in texts if x == "Failsafe: geofence, HOLD"]
    assert breach and 9.0 < breach[0] < 13.0, texts
    at = [m.y for t, m in got if m.get_type() == "LOCAL_POSITION_NED" and abs(t - breach[0]) < 0.1]
    assert at and at[0] > EDGE_E - 0.1, at                                  # judged where it crossed
    modes = [(t, ah_mode(m.custom_mode)) for t, m in got if m.get_type() == "HEARTBEAT" and t > breach[0] - 0.5]
    first = {}
    for t, md in modes:
        first.setdefault(md, t)
    assert D.AH_MODE_HOLD in first and D.AH_MODE_LAND in first, modes
    assert first[D.AH_MODE_HOLD] < first[D.AH_MODE_LAND]                    # held, then landed
    assert first[D.AH_MODE_LAND] - breach[0] == pytest.approx(2.0, abs=1.1)  # after 2 s (HEARTBEAT at 1 Hz)
    assert "Disarmed: landed" in [x for t, x in texts if t > first[D.AH_MODE_LAND]]
    assert not of("HEARTBEAT", 17.5)[-1].base_mode & D.MAV_MODE_FLAG_SAFETY_ARMED   # touchdown disarmed
