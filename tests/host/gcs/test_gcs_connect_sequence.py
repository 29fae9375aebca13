"""QGroundControl's initial-connect sequence (src/Vehicle/InitialConnectStateMachine.cc:
AUTOPILOT_VERSION, PROTOCOL_VERSION, standard modes, component information, parameters,
mission, fence and rally, each by the message QGC sends) walked against the firmware's
MAVLink node in the SITL binary (FlightApp on the bench), asserting every answer QGC waits for; then the
mode commands and COMMAND_INT, and the MAVFTP refusal MAVProxy waits on."""
from __future__ import annotations

import time

import pytest

from helpers.mav_helpers import int_from_bytewise, tunables
from sitl_link import Station, sitl


@pytest.fixture(scope="module")
def gs(make_target):
    make_target("sitl")
    with sitl(duration=50) as port:
        st = Station(port)
        yield st
        st.close()


def request(gs, msg_id: int, kind: str, p2: float = 0.0, cond=lambda m: True):
    D = gs.D
    assert gs.command(D.MAV_CMD_REQUEST_MESSAGE, msg_id, p2) == D.MAV_RESULT_ACCEPTED
    got = gs.wait(kind, 2.0, cond)
    assert got is not None, f"{kind} never came"
    return got


def test_qgc_initial_connect_sequence(gs):
    D = gs.D
    # 1. REQUEST_MESSAGE AUTOPILOT_VERSION: capabilities decide MAVLink 2, COMMAND_INT,
    #    MISSION_INT and the parameter encoding QGC uses
    av = request(gs, D.MAVLINK_MSG_ID_AUTOPILOT_VERSION, "AUTOPILOT_VERSION")
    caps = av.capabilities
    for bit in (D.MAV_PROTOCOL_CAPABILITY_MAVLINK2, D.MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
                D.MAV_PROTOCOL_CAPABILITY_MISSION_INT, D.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE,
                D.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED):
        assert caps & bit, f"capability bit {bit} missing"
    assert not caps & D.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST  # exactly one encoding
    assert not caps & D.MAV_PROTOCOL_CAPABILITY_FTP                  # no MAVFTP offered
    assert av.flight_sw_version != 0 and av.vendor_id != 0 and av.product_id != 0
    assert bytes(av.flight_custom_version).decode("ascii").isalnum()  # git hash as ASCII (non-PX4)
    # 2. PROTOCOL_VERSION: without it QGC falls back to MAVLink 1 (no signing)
    pv = request(gs, 300, "PROTOCOL_VERSION")
    assert pv.version == 200 and pv.max_version == 200 and pv.min_version <= 200
    # 3. standard modes: AVAILABLE_MODES by index 1..number_modes, then CURRENT_MODE
    first = request(gs, D.MAVLINK_MSG_ID_AVAILABLE_MODES, "AVAILABLE_MODES", 1, lambda m: m.mode_index == 1)
    modes = {first.mode_index: first}
    for k in range(2, first.number_modes + 1):
        modes[k] = request(gs, D.MAVLINK_MSG_ID_AVAILABLE_MODES, "AVAILABLE_MODES", k, lambda m, k=k: m.mode_index == k)
    by_name = {m.mode_name: m for m in modes.values()}
    assert {"MANUAL", "HOLD", "OFFBOARD", "RTL", "LAND", "MISSION"} <= set(by_name)
    assert by_name["LAND"].standard_mode == D.MAV_STANDARD_MODE_LAND
    assert by_name["HOLD"].standard_mode == D.MAV_STANDARD_MODE_POSITION_HOLD
    assert by_name["RTL"].standard_mode == D.MAV_STANDARD_MODE_SAFE_RECOVERY
    # QGC names HEARTBEAT.custom_mode by these words: PX4's layout on this link (MAVSDK's too)
    from pymavlink import mavutil
    assert mavutil.interpret_px4_mode(0, by_name["LAND"].custom_mode) == "LAND"
    assert mavutil.interpret_px4_mode(0, by_name["HOLD"].custom_mode) == "LOITER"
    assert len({m.custom_mode for m in modes.values()}) == len(modes)
    cur = request(gs, D.MAVLINK_MSG_ID_CURRENT_MODE, "CURRENT_MODE")
    hb = gs.wait("HEARTBEAT")
    assert cur.custom_mode == hb.custom_mode == by_name["MANUAL"].custom_mode
    # 4. component information: refused at once, so QGC moves on without a timeout
    assert gs.command(D.MAV_CMD_REQUEST_MESSAGE, 397)  # COMPONENT_METADATA (newer common.xml) == D.MAV_RESULT_UNSUPPORTED
    assert gs.command(D.MAV_CMD_REQUEST_MESSAGE, 395)  # COMPONENT_INFORMATION == D.MAV_RESULT_UNSUPPORTED
    # 5. parameters: every one, integers announced as INT32 and decodable byte-wise
    gs.m.mav.param_request_list_send(1, 1)
    got, end = {}, time.time() + 10
    table = tunables()
    while len(got) < len(table) and time.time() < end:
        v = gs.wait("PARAM_VALUE", 1.0)
        if v is not None:
            got[v.param_id] = v
    assert len(got) == len(table)
    for t in table:
        v = got[t["name"]]
        if t["type"] == "real32":
            assert v.param_type == D.MAV_PARAM_TYPE_REAL32 and v.param_value == pytest.approx(t["default"], rel=1e-6)
        else:
            assert v.param_type == D.MAV_PARAM_TYPE_INT32
            assert int_from_bytewise(v.param_value, D.MAV_PARAM_TYPE_INT32) == t["default"]
    # 6-8. mission, fence, rally: MISSION_REQUEST_LIST -> MISSION_COUNT (empty)
    for mtype in (D.MAV_MISSION_TYPE_MISSION, D.MAV_MISSION_TYPE_FENCE, D.MAV_MISSION_TYPE_RALLY):
        gs.m.mav.mission_request_list_send(1, 1, mtype)
        c = gs.wait("MISSION_COUNT", 2.0, lambda m, t=mtype: m.mission_type == t)
        assert c is not None and c.count == 0, mtype


def test_modes_by_name_and_commands(gs):
    D = gs.D
    mode = lambda: gs.wait("HEARTBEAT", 3.0).custom_mode
    # SET_MODE message (pymavlink's set_mode for non-PX4 autopilots)
    gs.m.mav.set_mode_send(1, D.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, D.AH_MODE_HOLD)
    assert gs.wait("HEARTBEAT", 3.0, lambda m: m.custom_mode == D.AH_MODE_HOLD) is not None
    # the standard-modes command by MAV_STANDARD_MODE
    assert gs.command(D.MAV_CMD_DO_SET_STANDARD_MODE, D.MAV_STANDARD_MODE_LAND) == D.MAV_RESULT_ACCEPTED
    assert gs.wait("CURRENT_MODE", 3.0, lambda m: m.standard_mode == D.MAV_STANDARD_MODE_LAND) is not None
    assert mode() == D.AH_MODE_LAND
    assert gs.command(D.MAV_CMD_DO_SET_STANDARD_MODE, D.MAV_STANDARD_MODE_ORBIT) == D.MAV_RESULT_DENIED
    # pymavlink / MAVProxy name the heartbeat's mode from its ArduCopter-numbered map
    from pymavlink import mavutil
    assert mavutil.mode_string_v10(gs.wait("HEARTBEAT")) == "LAND"
    assert gs.command(D.MAV_CMD_DO_SET_MODE, D.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, D.AH_MODE_MANUAL) == D.MAV_RESULT_ACCEPTED
    # disarmed: take-off, land and RTL are refused; DO_CHANGE_SPEED is range-checked
    assert gs.command(D.MAV_CMD_NAV_TAKEOFF, *[0] * 6, 2.0) == D.MAV_RESULT_DENIED
    assert gs.command(D.MAV_CMD_NAV_LAND) == D.MAV_RESULT_DENIED
    assert gs.command(D.MAV_CMD_NAV_RETURN_TO_LAUNCH) == D.MAV_RESULT_DENIED
    assert gs.command(D.MAV_CMD_DO_CHANGE_SPEED, 1, 0.8) == D.MAV_RESULT_ACCEPTED
    assert gs.command(D.MAV_CMD_DO_CHANGE_SPEED, 1, 50.0) == D.MAV_RESULT_DENIED
    # armed: take-off, RTL, land are accepted (on the bench the props are off, so the
    # vehicle never leaves the ground and says so: MAV_LANDED_STATE_ON_GROUND)
    assert gs.command(D.MAV_CMD_COMPONENT_ARM_DISARM, 1) == D.MAV_RESULT_ACCEPTED
    assert gs.command(D.MAV_CMD_NAV_TAKEOFF, *[0] * 6, 2.0) == D.MAV_RESULT_ACCEPTED
    assert mode() == D.AH_MODE_OFFBOARD
    assert gs.command(D.MAV_CMD_NAV_RETURN_TO_LAUNCH) == D.MAV_RESULT_ACCEPTED
    assert gs.wait("HEARTBEAT", 3.0, lambda m: m.custom_mode == D.AH_MODE_RTL) is not None
    assert gs.command(D.MAV_CMD_NAV_LAND) == D.MAV_RESULT_ACCEPTED
    assert gs.wait("HEARTBEAT", 3.0, lambda m: m.custom_mode == D.AH_MODE_LAND) is not None
    ess = gs.wait("EXTENDED_SYS_STATE", 3.0)
    assert ess is not None and ess.landed_state == D.MAV_LANDED_STATE_ON_GROUND
    # every COMMAND_INT gets its COMMAND_ACK, unknown ones UNSUPPORTED
    gs.m.mav.command_int_send(1, 1, D.MAV_FRAME_GLOBAL_INT, D.MAV_CMD_DO_SET_MODE, 0, 0,
                              D.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, D.AH_MODE_LAND, 0, 0, 0, 0, 0)
    assert gs.ack(D.MAV_CMD_DO_SET_MODE) == D.MAV_RESULT_ACCEPTED
    gs.m.mav.command_int_send(1, 1, D.MAV_FRAME_GLOBAL_INT, 31999, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    assert gs.ack(31999) == D.MAV_RESULT_UNSUPPORTED
    assert gs.command(D.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196) == D.MAV_RESULT_ACCEPTED


def test_mavftp_is_refused_at_once(gs):
    D = gs.D
    # OpenFileRO "@PARAM/param.pck" as MAVProxy's parameter download sends it
    name = b"@PARAM/param.pck"
    payload = bytearray(251)
    payload[0:2] = (7).to_bytes(2, "little")
    payload[3], payload[4] = 4, len(name)
    payload[12:12 + len(name)] = name
    t0 = time.time()
    gs.m.mav.file_transfer_protocol_send(0, 1, 1, list(payload))
    r = gs.wait("FILE_TRANSFER_PROTOCOL", 2.0)
    assert r is not None, "no MAVFTP answer"
    dt = time.time() - t0
    p = bytes(r.payload)
    assert int.from_bytes(p[0:2], "little") == 8 and p[3] == 129 and p[5] == 4  # NAK of the request
    assert dt < 0.5, f"NAK took {dt:.2f} s"
