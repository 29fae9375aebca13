"""The firmware's pick-and-place mission state machine (firmware/src/mission/,
through build/host/libah_fw.so) against a scripted vehicle: a first-order
follower of the position / joint setpoints whose thrust carries its own weight
plus whatever hangs on the hook. Every transition, every abort cause, the phase
timeouts, the start checks and the load inference are exercised; expectations
come from the mission description (geometry, speeds) and the config (tolerances,
timeouts), not from recorded runs."""
from __future__ import annotations

import math

import numpy as np
import pytest

fw_mission = pytest.importorskip("aerohook.fw.mission")
from aerohook.fw.mission import ABORTS, PHASES, Mission, default_config, default_description  # noqa: E402

from helpers.mission_vehicle import (DESC, DT, G, HAPPY, HOME, PICK_Z, PLACE_Z, Vehicle, first, fly,  # noqa: E402
                                     phases, started)


# ---- the happy path ---------------------------------------------------------------------

def test_every_phase_in_order_with_the_geometry_of_the_description():
    v = Vehicle()
    m = started(v)
    log = fly(m, v, 200.0, until=lambda o: o.phase == "done")
    assert phases(log) == HAPPY
    end = log[-1][1]
    assert end.success and not end.armed and end.abort == "none"
    yaw = (DESC["pallet_yaw"] + math.pi / 2 + math.pi) % (2 * math.pi) - math.pi
    flying = [o for _, o, _, _ in log if o.phase not in ("done",)]
    assert all(o.yaw == pytest.approx(yaw) for o in flying)   # joint 2 swings across the loop's plane
    d = default_description()

    def sp_at_end(phase):
        i = first(log, phase) - 1
        return log[i][1]

    # take-off straight up from home to the cruise altitude, the arm hanging
    o = sp_at_end("fly_to_pallet")
    assert np.allclose(o.position, [HOME[0], HOME[1], DESC["cruise_alt"]]) and np.allclose(o.joints, 0.0)
    # above the pallet, stowed
    o = sp_at_end("descend")
    assert np.allclose(o.position, [*DESC["pallet"][:2], DESC["cruise_alt"]])
    assert np.allclose(o.joints, [0.0, d["stow_angle"]])
    # the hanging hook would sit in the loop: base = pallet + hook_in_loop + hook_drop
    o = sp_at_end("lower_hook")
    assert np.allclose(o.position, [*DESC["pallet"][:2], PICK_Z])
    o = sp_at_end("lift")
    assert np.allclose(o.joints, 0.0) and np.allclose(o.position, [*DESC["pallet"][:2], PICK_Z])
    o = sp_at_end("carry")
    assert o.loaded and np.allclose(o.position, [*DESC["pallet"][:2], DESC["carry_alt"]])
    o = sp_at_end("place")
    assert o.loaded and np.allclose(o.position, [*DESC["place"][:2], DESC["carry_alt"]])
    o = sp_at_end("release")
    assert not o.loaded and np.allclose(o.position, [*DESC["place"][:2], PLACE_Z]) and np.allclose(o.joints, 0.0)
    o = sp_at_end("return")
    assert np.allclose(o.joints, [0.0, d["stow_angle"]])     # hook swung back out of the loop
    o = sp_at_end("land")
    assert np.allclose(o.position, [HOME[0], HOME[1], DESC["cruise_alt"]]) and np.allclose(o.joints, 0.0)
    # the vehicle is home on the ground
    assert np.allclose(log[-1][2], HOME, atol=1e-3)


def test_setpoints_move_at_the_description_speeds_and_joints_slew():
    v = Vehicle()
    m = started(v)
    log = fly(m, v, 200.0, until=lambda o: o.phase == "done")
    d = {**default_description(), **DESC}
    limit = {"takeoff": d["speed_z"], "fly_to_pallet": d["speed_xy"], "descend": d["speed_z"],
             "lift": d["speed_hook"], "carry": d["speed_xy"], "place": d["speed_hook"], "land": 0.3}
    for (_, a, _, _), (_, b, _, _) in zip(log, log[1:]):
        step = np.linalg.norm(b.position - a.position)
        if b.phase == a.phase and b.phase in limit:
            assert step <= limit[b.phase] * DT * (1 + 1e-9) + 1e-12
            if np.any(b.velocity):   # moving (not the arrival step): the feed-forward is the setpoint's motion
                assert np.allclose(b.velocity, (b.position - a.position) / DT, atol=1e-6)
        assert np.abs(b.joints - a.joints).max() <= d["joint_rate"] * DT * (1 + 1e-9) + 1e-12


def test_idle_is_disarmed_and_follows_the_estimate():
    m = Mission()
    o = m.step(1000, [0.5, 0.2, 0.3], [0, 0, 0])
    assert o.phase == "idle" and not o.armed and np.allclose(o.position, [0.5, 0.2, 0.3])
    m.abort()   # nothing to abort on the ground
    assert m.step(3000, [0.5, 0.2, 0.3], [0, 0, 0]).phase == "idle"


# ---- start checks ------------------------------------------------------------------------

def test_start_is_refused_while_flying_and_allowed_again_when_done():
    v = Vehicle()
    m = started(v)
    fly(m, v, 1.0)
    assert m.start(DESC, v.t_us, v.pos) == "busy"
    fly(m, v, 200.0, until=lambda o: o.phase == "done")
    assert m.start(DESC, v.t_us, v.pos, joints=v.joints) == "ok"


@pytest.mark.parametrize("bad", [{"pallet": [float("nan"), 0, 0]}, {"speed_xy": 0.0}, {"speed_z": -1.0},
                                 {"joint_rate": float("inf")}, {"pallet_mass": 0.0}, {"cruise_alt": 0.3},
                                 {"carry_alt": PICK_Z - 0.01}, {"stow_angle": 2.0}])
def test_bad_descriptions_are_refused(bad):
    m = Mission()
    assert not Mission.valid({**DESC, **bad})
    assert m.start({**DESC, **bad}, 0, HOME) == "bad_description"
    assert m.step(2000, HOME, [0, 0, 0]).phase == "idle"


@pytest.mark.parametrize("kw", [{"est_ok": False}, {"link_ok": False}])
def test_start_needs_a_healthy_estimate_and_link(kw):
    assert Mission().start(DESC, 0, HOME, **kw) == "not_ready"
    assert Mission().start(DESC, 0, [float("nan"), 0, 0]) == "not_ready"


def test_bad_config_is_refused():
    with pytest.raises(ValueError):
        Mission(no_such_field=1.0)
    with pytest.raises(ValueError):
        Mission(hold_s=float("nan"))


# ---- aborts ---------------------------------------------------------------------------------

def abort_then_land(m: Mission, v: Vehicle, cause: str, pallet_xy=None, hook_in_loop: bool = False, **kw) -> list:
    """Flies an abort to the end and checks it: the hold, then AbortLand never over the
    pallet (at ``pallet_xy``): with the hook possibly in the loop the pallet is set down
    (the setpoint reaches the set-down height) and joint 2 swings the hook out before any
    horizontal move; within clear_radius of the pallet the vehicle climbs clear_climb above
    the set-down height, moves level to clear_radius from it and only then descends;
    farther away it descends straight down."""
    cfg, d = default_config(), {**default_description(), **DESC}
    log = fly(m, v, 100.0, until=lambda o: o.phase == "done", **kw)
    seq = phases(log)
    assert seq[:3] == ["abort_hold", "abort_land", "done"] or seq[:2] == ["abort_hold", "abort_land"], seq
    hold = [r for r in log if r[1].phase == "abort_hold"]
    # the hold keeps the setpoint where it was for hold_s
    assert len(hold) * DT == pytest.approx(cfg["hold_s"], abs=2 * DT)
    assert all(np.allclose(r[1].position, hold[0][1].position) and np.allclose(r[1].velocity, 0) for r in hold)
    land = [r for r in log if r[1].phase == "abort_land"]
    start = hold[0][1].position
    xy = np.array([r[1].position[:2] for r in land])
    # "under": carried, it is set down under the vehicle, where the hold stopped it
    pallet = np.asarray(start[:2] if isinstance(pallet_xy, str) and pallet_xy == "under"
                        else pallet_xy if pallet_xy is not None else d["pallet"][:2], dtype=float)
    z_set = d["pallet"][2] + d["hook_in_loop"] + d["hook_drop"]
    near = np.hypot(*(start[:2] - pallet)) < cfg["clear_radius"]
    if not (near or hook_in_loop):
        assert np.allclose(xy, start[:2])   # straight down
    else:
        moved = [i for i in range(len(land)) if not np.allclose(xy[i], start[:2])]
        if near:
            assert moved, "sidestep expected"
            # level at the climb height while moving, and landed clear of the pallet
            assert all(land[i][1].position[2] >= z_set + cfg["clear_climb"] - 1e-9
                       for i in moved if not np.allclose(xy[i], xy[-1]))
            assert np.hypot(*(xy[-1] - pallet)) == pytest.approx(cfg["clear_radius"], abs=1e-6)
        first_move = moved[0] if moved else len(land)
        if hook_in_loop:
            before = land[:first_move]
            if hold[0][1].loaded:
                assert any(abs(r[1].position[2] - z_set) < 1e-9 for r in before)   # set down
            assert np.isclose(before[-1][1].joints[1], d["stow_angle"])         # hook out first
    end = log[-1][1]
    assert end.phase == "done" and not end.success and end.abort == cause and not end.armed
    return log


@pytest.mark.parametrize("phase", ["takeoff", "fly_to_pallet", "descend", "lower_hook", "lift", "carry", "place",
                                   "release", "return", "land"])
def test_abort_command_in_every_flying_phase(phase):
    v = Vehicle()
    m = started(v)
    fly(m, v, 200.0, until=lambda o: o.phase == phase)
    assert m.phase == phase
    # where the pallet is: at the pick point, under the hook while carried, at the place point
    pallet = {"carry": "under", "place": DESC["place"][:2], "release": DESC["place"][:2],
              "return": DESC["place"][:2], "land": DESC["place"][:2]}.get(phase, DESC["pallet"][:2])
    m.abort()
    abort_then_land(m, v, "command", pallet_xy=pallet,
                    hook_in_loop=phase in ("lower_hook", "lift", "carry", "place", "release"))


def test_not_caught_abort_leaves_the_hook_alone_and_lands_beside_the_pallet():
    """The hook missed (not caught at the carry altitude): no set-down, no swing that
    could hook the loop on the way out; level away from the pallet, then down."""
    cfg = default_config()
    v = Vehicle(hook=lambda v, ph: 0.0)
    m = started(v)
    log = fly(m, v, 200.0, until=lambda o: o.phase == "abort_hold")
    assert log[-1][1].abort == "not_caught"
    log = abort_then_land(m, v, "not_caught")
    land = [r for r in log if r[1].phase == "abort_land"]
    assert all(np.allclose(r[1].joints, 0.0) for r in land)
    end_xy = land[-1][1].position[:2]
    level = [r for r in land if not np.allclose(r[1].position[:2], end_xy)]   # until the sidestep ends
    assert level and all(r[1].position[2] >= DESC["carry_alt"] - 1e-9 for r in level)
    assert np.hypot(*(land[-1][1].position[:2] - np.array(DESC["pallet"][:2]))) >= cfg["clear_radius"] - 1e-6


def test_estimator_fault_and_invalid_estimates_abort():
    for kw in ({"est_ok": False}, {}):
        v = Vehicle()
        m = started(v)
        fly(m, v, 200.0, until=lambda o: o.phase == "carry")
        if kw:
            o = v.step(m, **kw)
        else:
            v.pos = np.array([np.nan, 0.0, 1.0])
            o = v.step(m)
            v.pos = np.array([1.0, 0.0, 1.0])
        assert o.phase == "abort_hold" and o.abort == "estimator_fault"
        assert np.all(np.isfinite(o.position))
        # the height is still usable: the carried pallet is set down, the hook swung out and
        # the vehicle moves clear of it (relative to the estimate) before it descends
        abort_then_land(m, v, "estimator_fault", pallet_xy="under", hook_in_loop=True)


def test_a_carried_pallet_is_not_let_go_on_abort():
    """Abort while carrying: the joint targets freeze (the hook stays in the loop) while
    the pallet is on the hook; the vehicle sets it down where it is, unhooks, and lands
    beside it."""
    v = Vehicle()
    m = started(v)
    fly(m, v, 200.0, until=lambda o: o.phase == "carry")
    fly(m, v, 0.5)
    joints = m.output().joints
    m.abort()
    log = abort_then_land(m, v, "command", pallet_xy="under", hook_in_loop=True)
    loaded = [r for r in log if r[1].loaded]
    assert loaded and all(np.allclose(r[1].joints, joints) for r in loaded)
    assert all(r[1].loaded for r in log if r[1].phase == "abort_hold")
    # the load went away on the ground (the set-down height), not in the air
    i = next(k for k, r in enumerate(log) if r[1].phase == "abort_land" and not r[1].loaded)
    assert log[i][2][2] < PLACE_Z + 0.03


def test_link_loss_shorter_than_the_timeout_is_tolerated_longer_aborts():
    cfg = default_config()
    v = Vehicle()
    m = started(v)
    fly(m, v, 200.0, until=lambda o: o.phase == "fly_to_pallet")
    fly(m, v, cfg["link_timeout"] - 0.1, link_ok=False)
    assert m.phase == "fly_to_pallet"
    fly(m, v, 0.2)          # back: the count starts again
    log = fly(m, v, cfg["link_timeout"] + 0.1, link_ok=False, until=lambda o: o.phase == "abort_hold")
    assert log[-1][1].phase == "abort_hold" and log[-1][1].abort == "link_loss"
    assert len(log) * DT == pytest.approx(cfg["link_timeout"], abs=2 * DT)
    abort_then_land(m, v, "link_loss")


def test_link_loss_while_landing_keeps_landing():
    v = Vehicle()
    m = started(v)
    fly(m, v, 200.0, until=lambda o: o.phase == "land")
    log = fly(m, v, 60.0, link_ok=False, until=lambda o: o.phase == "done")
    assert log[-1][1].success and log[-1][1].abort == "none"


# ---- timeouts and failed picks / places -------------------------------------------------------

def test_phase_timeout_is_the_leg_time_plus_the_margin():
    cfg = default_config()
    d = {**default_description(), **DESC}
    v = Vehicle()
    v.stuck = True          # e.g. a rotor failed: the setpoint runs away from the vehicle
    m = started(v)
    log = fly(m, v, 100.0, until=lambda o: o.phase != "takeoff")
    expect = (DESC["cruise_alt"] - HOME[2]) / d["speed_z"] + cfg["timeout_margin"]
    assert log[-1][1].phase == "abort_hold" and log[-1][1].abort == "timeout"
    assert log[-1][0] == pytest.approx(expect, abs=3 * DT)


def test_pallet_not_caught_aborts_at_the_carry_altitude():
    cfg = default_config()
    v = Vehicle(hook=lambda v, ph: 0.0)
    m = started(v)
    log = fly(m, v, 200.0, until=lambda o: o.phase == "abort_hold")
    assert log[-1][1].abort == "not_caught"
    i_lift = first(log, "lift")
    assert "carry" not in phases(log)
    # it waited catch_wait at the top (with the vehicle arrived) before giving up
    top = [r for r in log[i_lift:] if np.allclose(r[1].position[2], DESC["carry_alt"])]
    assert len(top) * DT >= cfg["catch_wait"]
    assert np.allclose(log[-1][1].joints, 0.0)   # the hook stays where it was


def test_pallet_that_stays_on_the_hook_is_not_placed():
    v = Vehicle()
    v.hook = lambda veh, ph: DESC["pallet_mass"] if ph in ("lift", "carry", "place") and (
        veh.load or veh.pos[2] > PICK_Z + 0.05) else veh.load
    m = started(v)
    log = fly(m, v, 300.0, until=lambda o: o.phase == "abort_hold")
    assert log[-1][1].abort == "not_placed" and "release" not in phases(log)


# ---- load inference ---------------------------------------------------------------------------

@pytest.mark.parametrize("mass", [1.3, 1.58, 2.0])
def test_load_inference_is_relative_to_the_empty_hook(mass):
    """Vehicle mass unknown to the mission: it still sees the pallet's 0.15 kg."""
    v = Vehicle(mass=mass)
    m = started(v)
    log = fly(m, v, 200.0, until=lambda o: o.phase == "release")
    carry = [r[1] for r in log if r[1].phase == "carry"]
    assert carry and all(o.loaded for o in carry)
    assert carry[-1].load_mass == pytest.approx(DESC["pallet_mass"], rel=1e-3)


def test_a_load_below_the_threshold_is_not_a_catch():
    frac = default_config()["load_fraction"]
    v = Vehicle(hook=lambda v, ph: 0.9 * frac * DESC["pallet_mass"] if ph == "lift" else v.load)
    m = started(v)
    log = fly(m, v, 200.0, until=lambda o: o.phase == "abort_hold")
    assert log[-1][1].abort == "not_caught"


def test_vertical_acceleration_is_not_mistaken_for_a_load():
    """Thrust that accelerates the vehicle up: T = m (g + a) carries no extra mass."""
    v = Vehicle(hook=lambda v, ph: 0.0)
    m = started(v)
    fly(m, v, 200.0, until=lambda o: o.phase == "lift")
    for _ in range(500):
        v.t_us += 2000
        o = m.step(v.t_us, v.pos, v.vel, v.joints, thrust_z=1.58 * (G + 2.0), accel_z=2.0)
        assert not o.loaded


def test_a_hook_sensor_overrides_the_inference():
    v = Vehicle(hook=lambda v, ph: 0.0)   # thrust says empty ...
    m = started(v)
    log = fly(m, v, 200.0, until=lambda o: o.phase == "carry",
              load_flag=None)
    assert log[-1][1].phase != "carry"
    v = Vehicle(hook=lambda v, ph: 0.0)
    m = started(v)
    fly(m, v, 200.0, until=lambda o: o.phase == "lift")
    log = fly(m, v, 200.0, until=lambda o: o.phase == "carry", load_flag=True)   # ... the sensor says loaded
    assert log[-1][1].phase == "carry" and log[-1][1].loaded


# ---- time ---------------------------------------------------------------------------------------

def test_a_stalled_caller_does_not_teleport_the_setpoint():
    v = Vehicle()
    m = started(v)
    fly(m, v, 200.0, until=lambda o: o.phase == "fly_to_pallet")
    a = m.output().position
    v.t_us += 10_000_000   # 10 s without a call
    b = m.step(v.t_us, v.pos, v.vel, v.joints, thrust_z=1.58 * G).position
    assert np.linalg.norm(b - a) <= default_description()["speed_xy"] * 0.1 + 1e-12
    # time going backwards moves nothing
    c = m.step(v.t_us - 5000, v.pos, v.vel, v.joints, thrust_z=1.58 * G).position
    assert np.allclose(c, b)


def test_names_agree_with_the_firmware():
    ffi, lib = fw_mission._lib()
    assert [ffi.string(lib.ahmis_phase_name(i)).decode() for i in range(len(PHASES))] == list(PHASES)
    assert [ffi.string(lib.ahmis_abort_name(i)).decode() for i in range(len(ABORTS))] == list(ABORTS)
