"""MAVLink 2 signing on the radio link: the key is set over USB only and kept like
the parameters; with SIGN_RADIO = 1 unsigned, wrongly signed and replayed commands
and parameter sets from the radio are dropped and counted. pymavlink signs the
ground station's frames; fixed frames below pin the wire format."""
from __future__ import annotations

import pytest

from helpers.mav_helpers import bytewise_int, D, fw, Gcs  # noqa: F401 (fw: the fixture)

RADIO, USB = 0, 1
KEY = bytes(range(32))
# MAVLink 2 frame (message signing spec): HEARTBEAT sysid 1 compid 1 seq 0 type 2 autopilot 0 base_mode 0 custom_mode 0 status 3
VEC_UNSIGNED = bytes.fromhex("FD 09 00 00 00 01 01 00 00 00 00 00 00 00 02 00 00 03 03 83 46")
VEC_SIGNED = bytes.fromhex("FD 09 01 00 00 01 01 00 00 00 00 00 00 00 02 00 00 03 03 64 BE "
                           "00 01 00 00 00 00 00 18 08 5F 80 07 01")


def test_pymavlink_reproduces_the_hardware_md_vectors():
    g = Gcs(sysid=1, compid=1, key=KEY, link_id=0, timestamp=1)
    assert g.frame("heartbeat", 2, 0, 0, 0, 3) == VEC_SIGNED
    assert Gcs(sysid=1, compid=1).frame("heartbeat", 2, 0, 0, 0, 3) == VEC_UNSIGNED


class Vehicle:
    def __init__(self, fw):
        self.n = fw.FwMavlink((RADIO, USB))
        self.t = 0
        self.rx = Gcs()

    def send(self, link: int, data: bytes, seconds: float = 0.4) -> list:
        self.n.feed(link, data)
        msgs = []
        for _ in range(int(seconds / 0.002)):
            self.t += 2000
            self.n.update(self.t)
            data_out = self.n.take_tx(link)
            if data_out:
                msgs += self.rx.parse(data_out)
        return msgs

    def enable_signing(self, key: bytes = KEY) -> None:
        usb = Gcs()
        self.send(USB, usb.frame("setup_signing", 1, 1, list(key), 0))
        self.send(USB, usb.frame("param_set", 1, 1, b"SIGN_RADIO", bytewise_int(1, D.MAV_PARAM_TYPE_UINT8),
                                 D.MAV_PARAM_TYPE_UINT8))
        assert self.n.counters(RADIO)["signing"] == 1


def acks(msgs):
    return [m for m in msgs if m.get_type() == "COMMAND_ACK"]


def test_hardware_md_vectors_against_the_firmware(fw):
    v = Vehicle(fw)
    v.enable_signing()
    c0 = v.n.counters(RADIO)
    v.send(RADIO, VEC_SIGNED)
    c1 = v.n.counters(RADIO)
    assert c1["rx_frames"] == c0["rx_frames"] + 1 and c1["rx_bad_signature"] == c0["rx_bad_signature"]
    v.send(RADIO, VEC_SIGNED)  # the same timestamp again: a replay
    c2 = v.n.counters(RADIO)
    assert c2["rx_frames"] == c1["rx_frames"] and c2["rx_bad_signature"] == c1["rx_bad_signature"] + 1
    forged = bytearray(VEC_SIGNED)
    forged[-1] ^= 0x01
    forged[22] = 0x05  # a newer timestamp, but the signature no longer matches
    v.send(RADIO, bytes(forged))
    c3 = v.n.counters(RADIO)
    assert c3["rx_bad_signature"] == c2["rx_bad_signature"] + 1 and c3["rx_frames"] == c2["rx_frames"]
    v.send(RADIO, VEC_UNSIGNED)  # an unsigned HEARTBEAT on the signed link: dropped and counted
    c4 = v.n.counters(RADIO)
    assert c4["rx_frames"] == c3["rx_frames"] and c4["rx_bad_signature"] == c3["rx_bad_signature"] + 1


def test_signed_commands_accepted_unsigned_wrong_key_replayed_rejected(fw):
    v = Vehicle(fw)
    v.enable_signing()
    unsigned = Gcs()
    good = Gcs(key=KEY, link_id=3, timestamp=1000)
    wrong = Gcs(key=bytes(31) + b"\x01", link_id=3, timestamp=5000)
    bad0 = v.n.counters(RADIO)["rx_bad_signature"]
    assert not acks(v.send(RADIO, unsigned.command(400, 1.0)))
    assert not acks(v.send(RADIO, wrong.command(400, 1.0)))
    assert not v.n.outputs().armed
    frame = good.command(400, 1.0)
    a = acks(v.send(RADIO, frame))
    assert len(a) == 1 and a[0].result == D.MAV_RESULT_ACCEPTED and v.n.outputs().armed
    assert acks(v.send(RADIO, good.command(400, 0.0)))[0].result == D.MAV_RESULT_ACCEPTED
    assert not acks(v.send(RADIO, frame))  # replayed arm: dropped
    assert not v.n.outputs().armed
    assert v.n.counters(RADIO)["rx_bad_signature"] == bad0 + 3
    # parameter sets: the same policy
    ps = (1, 1, b"TEL_ATT_HZ", 2.0, D.MAV_PARAM_TYPE_REAL32)
    v.send(RADIO, unsigned.frame("param_set", *ps))
    v.send(RADIO, wrong.frame("param_set", *ps))
    assert v.n.param("TEL_ATT_HZ") == pytest.approx(4.0)
    v.send(RADIO, good.frame("param_set", *ps))
    assert v.n.param("TEL_ATT_HZ") == pytest.approx(2.0)
    assert v.n.counters(RADIO)["rx_bad_signature"] == bad0 + 5
    # USB stays open (physical access)
    assert acks(v.send(USB, unsigned.command(400, 1.0)))[0].result == D.MAV_RESULT_ACCEPTED


def test_key_only_over_usb_outgoing_signed_and_persisted(fw):
    v = Vehicle(fw)
    radio = Gcs()
    v.send(RADIO, radio.frame("setup_signing", 1, 1, list(KEY), 0))
    assert v.n.counters(RADIO)["rx_refused"] == 1 and v.n.counters(RADIO)["signing"] == 0
    v.enable_signing()
    # the radio's own frames are signed with the key: pymavlink verifies them
    v.n.take_tx(RADIO)  # frames queued before the key existed went out unsigned
    checker = Gcs()
    checker.rx.signing.secret_key = KEY
    out = []
    for _ in range(600):
        v.t += 2000
        v.n.update(v.t)
        out += checker.parse(v.n.take_tx(RADIO))
    hbs = [m for m in out if m.get_type() == "HEARTBEAT"]
    assert hbs and all(m._signed for m in hbs) and not [m for m in out if m.get_type() == "BAD_DATA"]
    # a key from the radio cannot replace it
    v.send(RADIO, Gcs(key=KEY, timestamp=10**6).frame("setup_signing", 1, 1, [7] * 32, 0))
    good = Gcs(key=KEY, link_id=1, timestamp=2 * 10**6)
    assert acks(v.send(RADIO, good.command(400, 1.0)))[0].result == D.MAV_RESULT_ACCEPTED
    v.send(RADIO, good.command(400, 0.0))
    # kept across a reboot, like the parameters
    assert v.n.reboot(v.t) == 0
    assert v.n.counters(RADIO)["signing"] == 1
    assert not acks(v.send(RADIO, Gcs().command(400, 1.0)))
    assert acks(v.send(RADIO, good.command(400, 1.0)))[0].result == D.MAV_RESULT_ACCEPTED
    # an all-zero key from USB turns signing off
    v.send(USB, Gcs().frame("setup_signing", 1, 1, [0] * 32, 0))
    assert v.n.counters(RADIO)["signing"] == 0


def test_unsigned_heartbeats_on_the_signed_radio_do_not_hold_off_the_gcs_loss_failsafe(fw):
    # a ground station was heard (signed), then only unsigned GCS heartbeats arrive from
    # someone else in radio range, once a second: after FS_GCS_HOLD_S (5 s) the vehicle
    # must be in the GCS-loss HOLD all the same
    v = Vehicle(fw)
    v.enable_signing()
    good = Gcs(key=KEY, link_id=3, timestamp=1000)
    v.send(RADIO, good.heartbeat(), 0.1)
    bad0 = v.n.counters(RADIO)["rx_bad_signature"]
    stranger = Gcs(sysid=254)
    for _ in range(7):
        v.send(RADIO, stranger.heartbeat(), 1.0)
    assert v.n.outputs().failsafe & D.AH_FAILSAFE_GCS_HOLD
    assert v.n.counters(RADIO)["rx_bad_signature"] == bad0 + 7
    # signed heartbeats from the real ground station clear it
    v.send(RADIO, good.heartbeat(), 0.2)
    assert not v.n.outputs().failsafe & D.AH_FAILSAFE_GCS_HOLD


@pytest.mark.parametrize("name,args", [("heartbeat", (6, 8, 0, 0, 0)), ("param_request_list", (1, 1)),
                                       ("request_data_stream", (1, 1, 0, 4, 1))])
def test_unsigned_frames_of_any_id_are_dropped_on_the_signed_radio(fw, name, args):
    v = Vehicle(fw)
    v.enable_signing()
    v.send(USB, Gcs().heartbeat(), 1.0)  # the radio's PARAM_VALUE echoes of the set-up leave first
    v.n.take_tx(RADIO)
    c0 = v.n.counters(RADIO)
    msgs = v.send(RADIO, Gcs().frame(name, *args), 0.2)
    c1 = v.n.counters(RADIO)
    assert c1["rx_frames"] == c0["rx_frames"] and c1["rx_bad_signature"] == c0["rx_bad_signature"] + 1
    assert not [m for m in msgs if m.get_type() == "PARAM_VALUE"]
