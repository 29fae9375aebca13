"""Ground-station bookkeeping on synthetic MAVLink streams packed by pymavlink:
per-message rates, packet loss from sequence numbers, NED->ENU at the boundary,
and the dashboard text."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook import frames
from aerohook.mavlink import dialect as mavlink_dialect
from aerohook.gcs.dashboard import render
from aerohook.gcs.telemetry import Telemetry


def stream(seconds: float, rate: float, drop_every: int = 0):
    """(time, message) pairs as a receiver would decode them from the wire."""
    d = mavlink_dialect.load()
    tx = d.MAVLink(None, srcSystem=1, srcComponent=1)
    rx = d.MAVLink(None)
    q = frames.quat_enu_flu_to_ned_frd(np.roll(Rotation.from_euler("ZYX", [30, 5, -10], degrees=True).as_quat(), 1))
    for k in range(int(seconds * rate)):
        t = k / rate
        for msg in (d.MAVLink_heartbeat_message(2, 0, 128 | 1, 4, 4, 3),
                    d.MAVLink_attitude_quaternion_message(k, *q, 0.1, 0.2, 0.3, [0, 0, 0, 0]),
                    d.MAVLink_local_position_ned_message(k, 1.0, 2.0, -3.0, 0.0, 0.5, 0.0),
                    d.MAVLink_sys_status_message(0, 0, 0, 500, 15800, -1, 77, 0, 0, 0, 0, 0, 0)):
            buf = msg.pack(tx)
            seq = tx.seq
            tx.seq = (tx.seq + 1) % 256   # what MAVLink.send() does after packing
            if drop_every and seq % drop_every == 0:
                continue      # the radio lost this one
            yield t, rx.decode(bytearray(buf))


def test_rates_and_state_from_a_clean_stream():
    t = Telemetry()
    for now, msg in stream(3.0, 20.0):
        t.update(msg, now)
    now = 3.0 - 1 / 20.0
    rates = t.rates(now)
    for typ in ("HEARTBEAT", "ATTITUDE_QUATERNION", "LOCAL_POSITION_NED", "SYS_STATUS"):
        assert rates[typ] == pytest.approx(20.0, rel=0.02)
    assert t.link.lost == 0 and t.armed and t.mode == 4
    np.testing.assert_allclose(np.degrees(t.attitude_rpy), [-10, 5, 30], atol=1e-4)   # roll, pitch, yaw
    np.testing.assert_allclose(t.position_W, [2.0, 1.0, 3.0])
    np.testing.assert_allclose(t.rates_B, [0.1, -0.2, -0.3])
    assert t.battery_v == pytest.approx(15.8) and t.battery_remaining == 77


def test_packet_loss_is_counted_from_sequence_numbers():
    t = Telemetry()
    for now, msg in stream(5.0, 20.0, drop_every=10):
        t.update(msg, now)
    assert t.link.loss_ratio == pytest.approx(0.10, abs=0.005)


def test_link_lost_after_five_seconds_without_heartbeat_and_dashboard_says_so():
    t = Telemetry()
    for now, msg in stream(1.0, 10.0):
        t.update(msg, now)
    assert t.connected(1.0)
    text = render(t, 1.0)
    assert "CONNECTED" in text and "15.80 V" in text and "armed: YES" in text
    assert not t.connected(7.0)
    assert "LINK LOST" in render(t, 7.0)
    assert "NO HEARTBEAT" in render(Telemetry(), 0.0)
