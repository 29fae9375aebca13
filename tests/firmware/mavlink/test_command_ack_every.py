"""The command protocol (mavlink.io services/command.md): every command a ground
station sends, as COMMAND_LONG or as COMMAND_INT, gets exactly one COMMAND_ACK,
addressed back to its sender, with a MAV_RESULT value; commands addressed to another
system get none. Every MAV_CMD id of the dialect (common.xml and ours) is tried with
zero parameters (for the commands that act, the harmless choice: disarm, no reboot);
the vehicle stays disarmed and never asks for a reboot."""
from __future__ import annotations

from helpers.mav_helpers import D, fw, Gcs  # noqa: F401 (fw: the fixture)

USB = 1


def every_command() -> list[int]:
    return sorted({int(v) for k, v in vars(D).items() if k.startswith("MAV_CMD_") and isinstance(v, int)
                   and k != "MAV_CMD_ENUM_END" and 0 < v < 65536})


def acks_for(n, g: Gcs, frame: bytes, t: list[int]) -> list:
    n.feed(0, frame)
    msgs = []
    for _ in range(4):  # 8 ms: a reply is queued in the same pass and sent in the next ones
        t[0] += 2000
        n.update(t[0])
        msgs += g.parse(n.take_tx(0))
    return [m for m in msgs if m.get_type() == "COMMAND_ACK"]


def test_every_command_long_and_command_int_gets_one_ack(fw):
    n = fw.FwMavlink((USB,))
    g = Gcs(sysid=250, compid=191)
    results = {int(v) for k, v in vars(D).items() if k.startswith("MAV_RESULT_") and k != "MAV_RESULT_ENUM_END"}
    t = [0]
    cmds = every_command()
    assert len(cmds) > 150
    seen: dict[int, tuple[int, int]] = {}
    for cmd in cmds:
        got = []
        for frame in (g.command(cmd), g.frame("command_int", 1, 1, D.MAV_FRAME_GLOBAL_INT, cmd, 0, 0,
                                              0, 0, 0, 0, 0, 0, 0)):
            acks = acks_for(n, g, frame, t)
            assert len(acks) == 1, (cmd, acks)
            a = acks[0]
            assert a.command == cmd and a.result in results, (cmd, a)
            assert (a.target_system, a.target_component) == (250, 191), (cmd, a)
            assert a.get_srcSystem() == 1
            got.append(a.result)
        seen[cmd] = tuple(got)
        assert not n.outputs().armed and not n.outputs().reboot_requested, cmd
    # the same answer either way for a command without a position (COMMAND_INT's x / y are params 5 / 6)
    assert seen[D.MAV_CMD_REQUEST_MESSAGE][0] == seen[D.MAV_CMD_REQUEST_MESSAGE][1]
    accepted = sum(1 for a, _ in seen.values() if a == D.MAV_RESULT_ACCEPTED)
    unsupported = sum(1 for a, _ in seen.values() if a == D.MAV_RESULT_UNSUPPORTED)
    assert accepted >= 5 and unsupported >= 100, (accepted, unsupported)


def test_a_command_for_another_system_gets_no_ack(fw):
    n = fw.FwMavlink((USB,))
    g = Gcs()
    t = [0]
    assert acks_for(n, g, g.command(D.MAV_CMD_REQUEST_MESSAGE, D.MAVLINK_MSG_ID_AUTOPILOT_VERSION, target=7), t) == []
    frame = g.frame("command_int", 7, 1, D.MAV_FRAME_GLOBAL_INT, D.MAV_CMD_DO_SET_MODE, 0, 0, 1, 9, 0, 0, 0, 0, 0)
    assert acks_for(n, g, frame, t) == []
    assert len(acks_for(n, g, g.command(D.MAV_CMD_REQUEST_MESSAGE, D.MAVLINK_MSG_ID_AUTOPILOT_VERSION), t)) == 1
