"""Pick-and-place with the whole firmware in the loop (SITL).

The lockstep SITL (build/host/libah_fw.so: drivers on the chip simulators, the
estimator, the UAM controller, the XH430 chain, the ESC outputs, the MAVLink node and
the flight app's mission) flies the World with the pallet placed; the mission is
uploaded, started and aborted only over the firmware's USB MAVLink link, with frames
packed by pymavlink (project dialect). Success is judged on the World's truth (where
the pallet physically ends up, tilt, touchdown speed), the telemetry with pymavlink's
decoder against the dialect XML. Tolerances: the issue's 10 cm placement, 45 deg tilt
and 1 m/s touchdown crash limits.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from aerohook.mavlink import dialect as mavlink_dialect
from aerohook.sim.sitl import LINK_USB, Sitl, SitlConfig
from aerohook.sim.sitl_mission_spans import Hook
from aerohook.sim.sitl_mission import (MAV_CMD_AH_MISSION_ABORT, MAV_CMD_AH_MISSION_START, GroundStation,
                                       MissionPlan, fly_mission)

MAV = mavlink_dialect.load()
HAPPY = ["takeoff", "fly_to_pallet", "descend", "lower_hook", "lift", "carry", "place", "release", "return", "land",
         "done"]
# pallets within 0.2 m of the nominal (1, 0, 0), different seeds (sensor / camera noise)
CASES = [(1, (1.15, 0.10, 0.0), 0.0), (2, (0.88, -0.13, 0.0), 0.4)]


@pytest.fixture(scope="module", autouse=True)
def _fwlib(make_target):
    make_target("fwlib")


def _fly(plan: MissionPlan, seed: int = 0, on_step=None) -> tuple[dict, bytes]:
    raw = bytearray()
    holder: list[GroundStation] = []

    def on_tx(link: int, data: bytes, t_us: int) -> None:
        if link == LINK_USB:
            raw.extend(data)
        holder[0].on_tx(link, data, t_us)

    sitl = Sitl(SitlConfig(seed=seed), on_tx=on_tx)
    assert sitl.setup_ok
    gs = GroundStation(sitl)
    holder.append(gs)
    return fly_mission(sitl, gs, plan, on_step), bytes(raw)


@pytest.fixture(scope="module")
def flights():
    return {seed: _fly(MissionPlan(pallet=pal, pallet_yaw=yaw), seed) for seed, pal, yaw in CASES}


@pytest.mark.parametrize("seed", [c[0] for c in CASES])
def test_pick_and_place_succeeds_with_the_firmware_in_the_loop(flights, seed):
    r, _ = flights[seed]
    assert r["caught"] and r["carried"], r["phases"]
    assert r["placed"], r["texts"]
    assert r["place_error_m"] < 0.10, r["place_error_m"]
    assert not r["crashed"], (r["max_tilt_deg"], r["max_touchdown_speed_m_s"])
    assert [p for _, p in r["phases"]] == HAPPY
    assert r["mission_success_reported"]
    # home again, on the ground, motors off
    assert np.linalg.norm(np.subtract(r["vehicle_final_m"], r["vehicle_start_m"])) < 0.10
    assert not r["armed_at_end"]
    acks = {c: res for _, c, res in r["acks"]}
    assert acks[MAV_CMD_AH_MISSION_START] == MAV.MAV_RESULT_ACCEPTED


def test_phase_telemetry_decodes_with_pymavlink(flights):
    r, raw = flights[CASES[0][0]]
    parser = MAV.MAVLink(None)
    msgs = parser.parse_buffer(raw) or []
    assert parser.total_receive_errors == 0
    texts = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
    phases = [t[len("Mission: "):] for t in texts if t.startswith("Mission: ")]
    # the firmware's phase names are the dialect's AH_MISSION_PHASE entries, in their order
    enum = MAV.enums["AH_MISSION_PHASE"]
    names = {v: e.name[len("AH_MISSION_PHASE_"):].lower() for v, e in enum.items() if e.name.startswith("AH_MISSION_PHASE_")}
    assert phases == [names[v] for v in range(1, 12)]
    assert set(names.values()) >= set(phases) | {"abort_hold", "abort_land"}
    acks = [m for m in msgs if m.get_type() == "COMMAND_ACK" and m.command == MAV.MAV_CMD_AH_MISSION_START]
    assert [a.result for a in acks] == [MAV.MAV_RESULT_ACCEPTED]


def test_mission_status_message_tracks_the_phases_and_the_load(flights):
    r, raw = flights[CASES[0][0]]
    msgs = [m for m in MAV.MAVLink(None).parse_buffer(raw) or [] if m.get_type() == "AH_MISSION_STATUS"]
    seq = [m.phase for m in msgs]
    changes = [p for i, p in enumerate(seq) if i == 0 or p != seq[i - 1]]
    assert changes == [MAV.AH_MISSION_PHASE_IDLE] + [getattr(MAV, "AH_MISSION_PHASE_" + p.upper()) for p in HAPPY]
    gaps = np.diff([m.time_usec for m in msgs]) * 1e-6
    assert gaps.max() <= 1.05   # 1 Hz while flying, at least
    assert all(m.abort_cause == MAV.AH_MISSION_ABORT_NONE for m in msgs)
    carry = [m for m in msgs if m.phase == MAV.AH_MISSION_PHASE_CARRY]
    assert carry and all(m.flags & MAV.AH_MISSION_CARRYING for m in carry)
    # the thrust-inferred load is the pallet the World hangs on the hook (+-25 %)
    assert abs(float(np.median([m.load_mass for m in carry])) - r["pallet_mass_kg"]) < 0.25 * r["pallet_mass_kg"]
    after = [m for m in msgs if m.phase in (MAV.AH_MISSION_PHASE_RETURN, MAV.AH_MISSION_PHASE_LAND)]
    assert after and not any(m.flags & MAV.AH_MISSION_CARRYING for m in after)
    assert msgs[-1].phase == MAV.AH_MISSION_PHASE_DONE and msgs[-1].flags & MAV.AH_MISSION_SUCCESS


def test_start_refused_when_disarmed():
    def request_status(t, sitl, gs):
        if abs(t - 2.0) < 1e-6:
            gs.command(MAV.MAV_CMD_REQUEST_MESSAGE, MAV.MAVLINK_MSG_ID_AH_MISSION_STATUS)

    r, _ = _fly(MissionPlan(arm_at=1e9, start_at=1.5, max_seconds=3.0), on_step=Hook(request_status, at_s=(2.0,)))
    # on request: still idle, the uploaded mission stored
    st = [s for s in r["status"] if s[0] >= 2.0]
    assert st and st[0][1] == MAV.AH_MISSION_PHASE_IDLE and st[0][3] & MAV.AH_MISSION_LOADED
    assert [res for _, c, res in r["acks"] if c == MAV_CMD_AH_MISSION_START] == [MAV.MAV_RESULT_DENIED]
    assert any("refused: disarmed" in s for _, s in r["texts"])
    assert r["phases"] == []
    assert not r["armed_at_end"]
    assert abs(r["vehicle_final_m"][2] - r["vehicle_start_m"][2]) < 0.01


def test_bad_mission_refused_and_start_denied_without_one():
    # the hook hanging from cruise_alt 0.3 m would drag through the pallet: not a valid mission
    r, _ = _fly(MissionPlan(cruise_alt=0.3, start_at=2.0, max_seconds=3.0))
    assert any(s == "Mission refused: invalid description" for _, s in r["texts"]), r["texts"]
    assert [res for _, c, res in r["acks"] if c == MAV_CMD_AH_MISSION_START] == [MAV.MAV_RESULT_DENIED]
    assert any("refused: no mission" in s for _, s in r["texts"])
    assert r["phases"] == []
    r, _ = _fly(MissionPlan(pallet=(math.nan, 0.0, 0.0), world_pallet=(1.0, 0.0, 0.0), arm_at=1e9,
                                max_seconds=1.0))
    assert any(s == "Mission refused: invalid description" for _, s in r["texts"]), r["texts"]


def test_abort_mid_carry_sets_the_pallet_down_under_the_vehicle_and_lands_beside_it():
    r, _ = _fly(MissionPlan(abort_in="carry", abort_after_s=2.0, max_seconds=60.0))
    assert r["pallet_carried_at_abort"]
    assert [res for _, c, res in r["acks"] if c == MAV_CMD_AH_MISSION_ABORT] == [MAV.MAV_RESULT_ACCEPTED]
    assert [p for _, p in r["phases"]][-3:] == ["abort_hold", "abort_land", "done"]
    assert any(s == "Mission abort: command" for _, s in r["texts"])
    assert r["status"][-1][1:3] == (MAV.AH_MISSION_PHASE_DONE, MAV.AH_MISSION_ABORT_COMMAND)
    assert any(s == "Mission result: failed" for _, s in r["texts"])
    # the pallet rests on the ground under where the vehicle was when it was told to abort
    pal, at = np.array(r["pallet_final_m"]), np.array(r["vehicle_at_abort_m"])
    assert abs(pal[2]) < 1e-3
    assert np.hypot(*(pal[:2] - at[:2])) < 0.15
    # landed beside it (not on it, not flown home): on the ground, clear of the pallet's
    # footprint (feet 0.12 m out, pallet half-diagonal 0.125 m), motors off, no crash
    fin = np.array(r["vehicle_final_m"])
    assert abs(fin[2] - r["vehicle_start_m"][2]) < 0.02
    assert 0.12 + 0.125 < np.hypot(*(fin[:2] - pal[:2])) < 0.6
    assert r["pallet_strikes"] == 0 and not r["landed_on_pallet"]
    assert not r["armed_at_end"]
    assert not r["crashed"]


def test_gcs_link_loss_aborts_and_lands():
    cut_at: list[float] = []

    def silence_gcs(t, sitl, gs):
        if not cut_at and gs.phase == "fly_to_pallet":
            sitl.cfg.gcs_heartbeat_hz = 0.0   # the ground station goes quiet
            cut_at.append(t)

    r, _ = _fly(MissionPlan(max_seconds=40.0), on_step=Hook(silence_gcs, watch_downlink=True))
    t_abort = [t for t, s in r["texts"] if s == "Mission abort: link_loss"]
    assert len(t_abort) == 1, r["texts"]
    # FS_GCS_HOLD_S (5 s) after the last heartbeat (<= 1 s before the cut) + the mission's 2 s link timeout
    assert cut_at[0] + 5.0 + 2.0 - 1.0 <= t_abort[0] <= cut_at[0] + 5.0 + 2.0 + 0.1
    assert [p for _, p in r["phases"]][-3:] == ["abort_hold", "abort_land", "done"]
    assert abs(r["vehicle_final_m"][2] - r["vehicle_start_m"][2]) < 0.02
    assert not r["armed_at_end"] and not r["crashed"]


def test_camera_loss_aborts_on_the_estimator_fault_and_lands_safely():
    cut_at: list[float] = []

    def blind(t, sitl, gs):
        if not cut_at and gs.phase == "fly_to_pallet":
            sitl.cfg.camera_hz = 0.0   # the Raspberry Pi's poses stop: dead reckoning only
            cut_at.append(t)

    r, _ = _fly(MissionPlan(max_seconds=40.0), on_step=Hook(blind, watch_downlink=True))
    t_abort = [t for t, s in r["texts"] if s == "Mission abort: estimator_fault"]
    assert len(t_abort) == 1 and t_abort[0] > cut_at[0], r["texts"]
    assert not r["caught"]
    assert [p for _, p in r["phases"]][-3:] == ["abort_hold", "abort_land", "done"]
    # down without a position fix: on the ground, level, slow touchdown, motors off
    assert abs(r["vehicle_final_m"][2] - r["vehicle_start_m"][2]) < 0.02
    assert not r["crashed"], (r["max_tilt_deg"], r["max_touchdown_speed_m_s"])
    assert r["max_tilt_deg"] < 20.0
    assert not r["armed_at_end"]


def test_land_mode_from_the_ground_station_aborts_the_mission():
    sent: list[float] = []

    def land(t, sitl, gs):
        if not sent and gs.phase == "fly_to_pallet":
            gs.command(MAV.MAV_CMD_DO_SET_MODE, MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MAV.AH_MODE_LAND)
            sent.append(t)

    r, _ = _fly(MissionPlan(max_seconds=30.0), on_step=Hook(land, watch_downlink=True))
    assert [res for _, c, res in r["acks"] if c == MAV.MAV_CMD_DO_SET_MODE] == [MAV.MAV_RESULT_ACCEPTED]
    t_abort = [t for t, s in r["texts"] if s == "Mission abort: command"]
    assert len(t_abort) == 1 and 0.0 <= t_abort[0] - sent[0] < 0.1
    assert [p for _, p in r["phases"]][-3:] == ["abort_hold", "abort_land", "done"]
    assert abs(r["vehicle_final_m"][2] - r["vehicle_start_m"][2]) < 0.02
    assert not r["armed_at_end"] and not r["crashed"]


def test_compiled_spans_fly_the_mission_of_the_step_by_step_loop():
    """The same seeded mission flown in compiled spans and one step at a time (a per-step
    hook keeps fly_mission in its loop): the same figures, the same downlink bytes."""
    plan = MissionPlan(max_seconds=8.0)  # upload, arm, start, take-off and on towards the pallet
    spans, raw_spans = _fly(plan, seed=3)
    steps, raw_steps = _fly(plan, seed=3, on_step=lambda t, sitl, gs: None)
    spans.pop("wall_s"), steps.pop("wall_s")
    assert [p for _, p in spans["phases"]][:2] == ["takeoff", "fly_to_pallet"]
    assert spans == steps
    assert raw_spans == raw_steps and len(raw_spans) > 10_000
