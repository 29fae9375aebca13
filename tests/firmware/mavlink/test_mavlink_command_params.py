"""Commands per the MAVLink command protocol: a needed parameter that is NaN,
infinite or outside its domain is answered DENIED, a command or value the vehicle
does not implement UNSUPPORTED, each with the reason in a STATUSTEXT; nothing
changes on the vehicle. pymavlink (project dialect) is the ground station."""
from __future__ import annotations

import math

import pytest

from helpers.mav_helpers import D, fw, Gcs  # noqa: F401 (fw: the fixture)

USB = 1
NAN, INF = math.nan, math.inf


def exchange(fw, frame: bytes, seconds: float = 0.2):
    n = fw.FwMavlink((USB,))
    g = Gcs()
    t, msgs = 0, []
    n.feed(0, frame)
    for _ in range(int(seconds / 0.002)):
        t += 2000
        n.update(t)
        msgs += g.parse(n.take_tx(0))
    return n, msgs


def answer(msgs, cmd):
    acks = [m for m in msgs if m.get_type() == "COMMAND_ACK" and m.command == cmd]
    texts = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
    assert len(acks) == 1, msgs
    return acks[0].result, texts


@pytest.mark.parametrize("cmd,params,why", [
    (D.MAV_CMD_REQUEST_MESSAGE, (NAN,), "param1 NaN"),            # was ACCEPTED
    (D.MAV_CMD_REQUEST_MESSAGE, (INF,), "param1 infinite"),
    (D.MAV_CMD_REQUEST_MESSAGE, (33.5,), "param1 not an integer"),
    (D.MAV_CMD_SET_MESSAGE_INTERVAL, (33, NAN), "param2 NaN"),
    (D.MAV_CMD_SET_MESSAGE_INTERVAL, (NAN, 1e5), "param1 NaN"),
    (D.MAV_CMD_COMPONENT_ARM_DISARM, (NAN,), "param1 NaN"),
    (D.MAV_CMD_COMPONENT_ARM_DISARM, (0.5,), "param1 not 0 or 1"),
    (D.MAV_CMD_DO_SET_MODE, (NAN, 3), "param1 NaN"),
    (D.MAV_CMD_DO_SET_MODE, (1, INF), "param2 infinite"),
    (D.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, (NAN,), "param1 NaN"),
    (D.MAV_CMD_AH_SET_JOINT_TARGET, (0.1, 0.1, -1.0), "param3 negative"),
])
def test_a_needed_parameter_that_is_not_a_usable_number_is_denied_with_the_reason(fw, cmd, params, why):
    n, msgs = exchange(fw, Gcs().command(cmd, *params))
    result, texts = answer(msgs, cmd)
    assert result == D.MAV_RESULT_DENIED
    assert f"CMD {cmd} denied: {why}" in texts
    assert not n.outputs().armed and not n.outputs().reboot_requested


def test_unused_parameters_may_be_nan(fw):
    # MAVLink: unused parameters are ignored; REQUEST_MESSAGE reads param1 only
    p = (D.MAVLINK_MSG_ID_HEARTBEAT, NAN, NAN, NAN, NAN, NAN, NAN)
    _, msgs = exchange(fw, Gcs().command(D.MAV_CMD_REQUEST_MESSAGE, *p))
    assert answer(msgs, D.MAV_CMD_REQUEST_MESSAGE)[0] == D.MAV_RESULT_ACCEPTED


@pytest.mark.parametrize("cmd,params,result,why", [
    (D.MAV_CMD_REQUEST_MESSAGE, (12345,), D.MAV_RESULT_UNSUPPORTED, "Message 12345 not available"),
    (D.MAV_CMD_SET_MESSAGE_INTERVAL, (12345, 1e5), D.MAV_RESULT_UNSUPPORTED, "Message 12345 not available"),
    (D.MAV_CMD_SET_MESSAGE_INTERVAL, (D.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 10.0), D.MAV_RESULT_DENIED, "Interval refused"),
    (D.MAV_CMD_DO_SET_MODE, (1, 17), D.MAV_RESULT_DENIED, "Mode 17 unknown"),
    (D.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, (3,), D.MAV_RESULT_UNSUPPORTED, "Reboot: only param1 = 1"),
    (D.MAV_CMD_DO_SET_SERVO, (1,), D.MAV_RESULT_UNSUPPORTED, "CMD 183 unsupported"),
])
def test_an_unknown_value_or_command_is_refused_with_the_reason(fw, cmd, params, result, why):
    _, msgs = exchange(fw, Gcs().command(cmd, *params))
    got, texts = answer(msgs, cmd)
    assert got == result and any(t.startswith(why) for t in texts), texts


def test_command_int_is_answered_unsupported(fw):
    """COMMAND_INT is answered like COMMAND_LONG: a command the vehicle does not have is
    UNSUPPORTED with the reason, and changes nothing."""
    frame = Gcs().frame("command_int", 1, 1, 0, D.MAV_CMD_DO_SET_SERVO, 0, 0, 1.0, 1500, 0, 0, 0, 0, 0)
    n, msgs = exchange(fw, frame)
    got, texts = answer(msgs, D.MAV_CMD_DO_SET_SERVO)
    assert got == D.MAV_RESULT_UNSUPPORTED and any(t.startswith("CMD 183 unsupported") for t in texts), texts
    assert not n.outputs().armed


def test_arm_with_an_unset_force_parameter_is_a_plain_arm(fw):
    """MAVSDK leaves unset COMMAND_LONG parameters NaN: ARM's param2 NaN is "no force"
    (the pre-arm checks still run), not a refusal."""
    _, msgs = exchange(fw, Gcs().command(D.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, NAN))
    got, texts = answer(msgs, D.MAV_CMD_COMPONENT_ARM_DISARM)
    assert got is not None and not any("param2" in t for t in texts), texts
