"""A pick-and-place planned as standard mission items, uploaded over the standard
mission protocol to the flying SITL (the whole firmware in lockstep with the world),
is flown by the same mission engine as AH_PICK_PLACE_MISSION: the flight app accepts
it, MAV_CMD_MISSION_START starts it, the vehicle climbs and flies towards the pallet
while the heartbeat says MISSION and MISSION_CURRENT / MISSION_ITEM_REACHED follow the
engine's phases. 12 simulated seconds (about 5 s here)."""
from __future__ import annotations

import math

import pytest

from aerohook.gcs.modes import ah_mode


def pick_and_place(D, speed: float | None = None, pallet_east: float = 1.0) -> list:
    """Pallet at ENU (1, 0, 0): north 0, east 1 (``pallet_east``); place at ENU (0, 1, 0):
    north 1, east 0; with a DO_CHANGE_SPEED (ground speed) item first when ``speed`` is given."""
    ned = D.MAV_FRAME_LOCAL_NED  # x north, y east (m * 1e4), z down
    items = [(D.MAV_CMD_NAV_TAKEOFF, ned, (0, 0, 0, 0), 0, 0, -1.0),
             (D.MAV_CMD_NAV_WAYPOINT, ned, (0, 0, 0, 90.0), 0, round(pallet_east * 1e4), -1.0),  # heading 90 deg: ENU yaw 0
             (D.MAV_CMD_DO_GRIPPER, D.MAV_FRAME_MISSION, (1, 1, 0, 0), 0, 0, 0),
             (D.MAV_CMD_NAV_WAYPOINT, ned, (0, 0, 0, 90.0), 10000, 0, -1.0),
             (D.MAV_CMD_DO_GRIPPER, D.MAV_FRAME_MISSION, (1, 0, 0, 0), 0, 0, 0),
             (D.MAV_CMD_NAV_LAND, ned, (0, 0, 0, 0), 0, 0, 0.0)]
    if speed is not None:
        items.insert(0, (D.MAV_CMD_DO_CHANGE_SPEED, D.MAV_FRAME_MISSION, (1, speed, -1, 0), 0, 0, 0))
    return items


def fly(seconds: float, speed: float | None = None, on_leg=None, pallet_east: float = 1.0):
    """Upload at 0.5 s, arm at 1.5 s, MISSION_START at 2 s; every USB message with its time.
    ``on_leg(sim, seconds since the leg to the pallet began)`` runs each step from then on."""
    from aerohook.sim.sitl import LINK_USB, Sitl, SitlConfig

    got: list = []
    sitl_ref: list = []
    requests: list[int] = []  # MISSION_REQUEST_INT seqs not answered yet

    leg: list[float] = []

    def on_tx(link, data, t_us):
        if link == LINK_USB and sitl_ref:
            for m in sitl_ref[0].gcs_rx.parse_buffer(data) or []:
                got.append((t_us * 1e-6, m))
                if m.get_type() == "MISSION_REQUEST_INT":
                    requests.append(m.seq)
                if m.get_type() == "STATUSTEXT" and m.text == "Mission: fly_to_pallet" and not leg:
                    leg.append(t_us * 1e-6)

    s = Sitl(SitlConfig(seed=3), on_tx=on_tx)
    sitl_ref.append(s)
    D, g = s.mavmod, s.gcs
    items = pick_and_place(D, speed, pallet_east)
    sent = set()

    def each(sim):
        t = sim.t_us * 1e-6
        if abs(t - 0.5) < 5e-4:
            sim.send(LINK_USB, g.mission_count_encode(1, 1, len(items), 0).pack(g))
        while requests:
            seq = requests.pop(0)
            if seq not in sent:
                sent.add(seq)
                c, f, p, x, y, z = items[seq]
                sim.send(LINK_USB, g.mission_item_int_encode(1, 1, seq, f, c, 0, 1, *p, x, y, z, 0).pack(g))
        if abs(t - 1.5) < 5e-4:
            sim.send(LINK_USB, g.command_long_encode(1, 1, D.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0).pack(g))
        if abs(t - 2.0) < 5e-4:
            sim.send(LINK_USB, g.command_long_encode(1, 1, D.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0).pack(g))
        if leg and on_leg is not None:
            on_leg(sim, t - leg[0])

    s.run_for(seconds, each)
    return D, got


def test_standard_items_fly_in_the_mission_engine(make_target):
    make_target("fwlib")
    D, got = fly(12.0)

    def of(kind):
        return [(t, m) for t, m in got if m.get_type() == kind]

    acks = of("MISSION_ACK")
    assert acks and acks[-1][1].type == D.MAV_MISSION_ACCEPTED, [a.type for _, a in acks]
    texts = [m.text for _, m in of("STATUSTEXT")]
    assert any(t.startswith("Mission accepted") for t in texts), texts        # the flight app's own rules
    assert [m.result for _, m in of("COMMAND_ACK") if m.command == D.MAV_CMD_MISSION_START] == [D.MAV_RESULT_ACCEPTED]
    assert {"Mission: takeoff", "Mission: fly_to_pallet", "Mission: lower_hook"} <= set(texts), texts
    assert D.AH_MODE_MISSION in {ah_mode(m.custom_mode) for _, m in of("HEARTBEAT")}  # either numbering
    assert {0, 1} <= {m.seq for _, m in of("MISSION_ITEM_REACHED")}            # take-off, pallet waypoint done
    assert {1, 2} <= {m.seq for _, m in of("MISSION_CURRENT")}                 # then the gripper grab
    lp = [m for _, m in of("LOCAL_POSITION_NED")]
    assert max(-m.z for m in lp) == pytest.approx(1.0, abs=0.1)   # the cruise altitude the waypoint gives
    assert (lp[-1].x, lp[-1].y) == pytest.approx((0.0, 1.0), abs=0.1)  # over the pallet: 1 m east


def test_do_change_speed_item_sets_the_transit_speed(make_target):
    """A DO_CHANGE_SPEED item (ground speed 0.25 m/s, half the engine's default) sets the
    speed of the leg to the pallet: the vehicle cruises at the commanded speed (its
    position loop follows a set-point ramped at it; the catch-up at the leg's start
    overshoots by about a third, at any speed)."""
    make_target("fwlib")
    speed = 0.25
    D, got = fly(14.0, speed)
    texts = [(t, m.text) for t, m in got if m.get_type() == "STATUSTEXT"]
    t_leg = next(t for t, x in texts if x == "Mission: fly_to_pallet")
    t_end = next(t for t, x in texts if x == "Mission: lower_hook")
    v = [math.hypot(m.vx, m.vy) for t, m in got if m.get_type() == "LOCAL_POSITION_NED" and t_leg <= t <= t_end]
    cruise = sorted(x for x in v if x > 0.5 * speed)
    assert len(cruise) > 100, len(cruise)                      # LOCAL_POSITION_NED at 50 Hz: over 2 s moving
    assert cruise[len(cruise) // 2] == pytest.approx(speed, rel=0.12), cruise[len(cruise) // 2]
    assert max(v) < 0.5                                        # never the default's cruise


def test_do_change_speed_command_changes_the_running_leg(make_target):
    """MAV_CMD_DO_CHANGE_SPEED sent 3 s into the 2 m leg to the pallet (flown at the
    item's 0.2 m/s) doubles the speed of that very leg, as PX4's cruise speed changes
    in a running mission; NaN, negative and more than GF_MAX_SPEED (3 m/s) are DENIED
    and leave the speed alone, -1 (no change) is ACCEPTED."""
    make_target("fwlib")
    slow, fast = 0.2, 0.4
    asks = {0.5: math.nan, 0.7: -0.5, 0.9: 4.0, 1.1: -1.0, 3.0: fast}   # [s into the leg] -> param2

    def on_leg(sim, dt):
        for t, v in asks.items():
            if abs(dt - t) < 5e-4:
                sim.send(sim_link, sim.gcs.command_long_encode(1, 1, sim.mavmod.MAV_CMD_DO_CHANGE_SPEED, 0, 1, v, -1,
                                                               0, 0, 0, 0).pack(sim.gcs))

    from aerohook.sim.sitl import LINK_USB as sim_link
    D, got = fly(12.0, slow, on_leg, pallet_east=2.0)
    assert [m.result for _, m in got if m.get_type() == "COMMAND_ACK" and m.command == D.MAV_CMD_DO_CHANGE_SPEED] == [
        D.MAV_RESULT_DENIED, D.MAV_RESULT_DENIED, D.MAV_RESULT_DENIED, D.MAV_RESULT_ACCEPTED, D.MAV_RESULT_ACCEPTED]
    texts = [(t, m.text) for t, m in got if m.get_type() == "STATUSTEXT"]
    t_leg = next(t for t, x in texts if x == "Mission: fly_to_pallet")
    t_end = next(t for t, x in texts if x == "Mission: descend")

    def speeds(t0, t1):
        v = sorted(math.hypot(m.vx, m.vy) for t, m in got if m.get_type() == "LOCAL_POSITION_NED" and t0 <= t <= t1)
        return v[len(v) // 2], len(v)

    # the position loop catches up with a set-point ramp for about 1.5 s (overshooting by a third)
    before, n0 = speeds(t_leg + 1.5, t_leg + 3.0)     # the denied asks came before
    after, n1 = speeds(t_leg + 4.5, t_end - 0.6)      # before the slow-down above the pallet
    assert n0 > 30 and n1 > 30, (n0, n1)
    assert before == pytest.approx(slow, rel=0.15), before
    assert after == pytest.approx(fast, rel=0.15), after
