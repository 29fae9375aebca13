"""MAV_CMD_SET_MESSAGE_INTERVAL for the ground-station streams (GLOBAL_POSITION_INT,
ATTITUDE, EXTENDED_SYS_STATE, VFR_HUD, BATTERY_STATUS), as MAVSDK's telemetry plugin
sets them: the rate asked for, -1 off, 0 the default again, anything else DENIED;
a message the node does not stream stays UNSUPPORTED. Counted against the vehicle's
own clock (the host library steps it) at the message level."""
from __future__ import annotations

import pytest

from helpers.mav_helpers import D, fw, Gcs  # noqa: F401 (fw: the fixture)

USB = 1


def run(node, g, t, seconds, feed=None):
    if feed:
        node.feed(0, feed)
    out = []
    for _ in range(int(seconds * 1e6 / 2000)):
        t[0] += 2000
        node.update(t[0])
        data = node.take_tx(0)
        if data:
            out += g.parse(data)
    return out


def test_set_message_interval_of_the_gcs_streams(fw):
    node = fw.FwMavlink((USB,))
    node.healthy_inputs()
    node.push_inputs()
    g, t = Gcs(), [0]
    run(node, g, t, 1.0)
    ess = D.MAVLINK_MSG_ID_EXTENDED_SYS_STATE

    def ack(msgs):
        return [m.result for m in msgs if m.get_type() == "COMMAND_ACK" and m.command == D.MAV_CMD_SET_MESSAGE_INTERVAL]

    def count(msgs):
        return len([m for m in msgs if m.get_type() == "EXTENDED_SYS_STATE"])

    assert count(run(node, g, t, 4.0)) in (4, 5)                       # the default: 1 Hz
    msgs = run(node, g, t, 0.02, g.command(D.MAV_CMD_SET_MESSAGE_INTERVAL, ess, 200000))
    assert ack(msgs) == [D.MAV_RESULT_ACCEPTED]
    assert count(run(node, g, t, 4.0)) in (20, 21)                     # 5 Hz, as asked
    assert ack(run(node, g, t, 0.02, g.command(D.MAV_CMD_SET_MESSAGE_INTERVAL, ess, -1))) == [D.MAV_RESULT_ACCEPTED]
    assert count(run(node, g, t, 3.0)) == 0                            # off
    assert ack(run(node, g, t, 0.02, g.command(D.MAV_CMD_SET_MESSAGE_INTERVAL, ess, 0))) == [D.MAV_RESULT_ACCEPTED]
    assert count(run(node, g, t, 4.0)) in (4, 5)                       # the default again
    assert ack(run(node, g, t, 0.05, g.command(D.MAV_CMD_SET_MESSAGE_INTERVAL, ess, 10))) == [D.MAV_RESULT_DENIED]
    # a message nothing streams
    assert ack(run(node, g, t, 0.05, g.command(D.MAV_CMD_SET_MESSAGE_INTERVAL, 12345, 100000))) == [
        D.MAV_RESULT_UNSUPPORTED]
