"""tlog writing/reading (pymavlink and mavlogdump as the independent readers),
crash safety of `aerohook log` under kill -9, frame conversions at the MAVLink
boundary (checked with scipy), and `aerohook plot` on a log."""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook import frames
from aerohook.mavlink import dialect as mavlink_dialect
from aerohook.mavlink.tlog import TlogWriter, count_messages, read_messages

VENV_BIN = Path(sys.executable).parent


def mav():
    d = mavlink_dialect.load()
    return d, d.MAVLink(None, srcSystem=1, srcComponent=1)


def synthetic_flight(path: Path, seconds: float = 4.0, rate: float = 50.0) -> int:
    """A log of a vehicle climbing and turning, packed by pymavlink itself."""
    d, m = mav()
    n = 0
    t0 = 1_700_000_000_000_000
    with TlogWriter(path) as log:
        for k in range(int(seconds * rate)):
            t = k / rate
            yaw = 0.5 * t
            q_enu = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
            q = frames.quat_enu_flu_to_ned_frd(q_enu)
            p_enu = np.array([0.2 * t, 0.0, 1.0 + 0.1 * t])
            p = frames.enu_to_ned(p_enu)
            msgs = [
                d.MAVLink_heartbeat_message(2, 0, 0, 0, 3, 3),
                d.MAVLink_attitude_quaternion_message(int(t * 1e3), *q, 0.0, 0.0, -0.5, [0, 0, 0, 0]),
                d.MAVLink_local_position_ned_message(int(t * 1e3), *p, 0.2, 0.0, -0.1),
                d.MAVLink_servo_output_raw_message(int(t * 1e6), 0, 1510, 1505, 1512, 1508, 0, 0, 0, 0),
                d.MAVLink_ah_joint_state_message(int(t * 1e6), [0.3 * np.sin(t), 0.1], [0.3 * np.cos(t), 0.0],
                                                  [0.0, 0.0], [0.0, 0.0], 3, 3),
            ]
            for msg in msgs:
                log.write(msg.pack(m), t_us=t0 + int(t * 1e6))
                m.seq = (m.seq + 1) % 256   # what MAVLink.send() does after packing
                n += 1
    return n


def test_frame_conversions_match_scipy():
    rng = np.random.default_rng(3)
    for _ in range(20):
        r_enu_flu = Rotation.random(random_state=rng)
        # independent construction: R_ned_frd = T R T' with the axis-swap matrices built by scipy
        ned_from_enu = Rotation.from_matrix([[0, 1, 0], [1, 0, 0], [0, 0, -1]] @ np.eye(3))
        flu_from_frd = Rotation.from_rotvec([np.pi, 0, 0])   # FRD = FLU rotated 180 deg about x
        want = ned_from_enu.as_matrix() @ r_enu_flu.as_matrix() @ flu_from_frd.as_matrix()
        q = frames.quat_enu_flu_to_ned_frd(np.roll(r_enu_flu.as_quat(), 1))
        np.testing.assert_allclose(Rotation.from_quat(np.roll(q, -1)).as_matrix(), want, atol=1e-12)
    np.testing.assert_allclose(frames.ned_to_enu([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0])
    # level, nose north in ENU (yaw +90 deg) is yaw 0 in NED
    q = frames.quat_enu_flu_to_ned_frd(np.roll(Rotation.from_euler("z", 90, degrees=True).as_quat(), 1))
    assert abs(Rotation.from_quat(np.roll(q, -1)).as_euler("ZYX")[0]) < 1e-12


def test_tlog_round_trip_with_pymavlink_and_mavlogdump(tmp_path):
    log = tmp_path / "flight.tlog"
    n = synthetic_flight(log, seconds=1.0)
    counts = count_messages(log)
    assert sum(counts.values()) == n and counts["AH_JOINT_STATE"] == 50
    # timestamps survive: 50 Hz records one after the other
    stamps = [m._timestamp for m in read_messages(log, types=["HEARTBEAT"])]
    np.testing.assert_allclose(np.diff(stamps), 0.02, atol=1e-6)
    # mavlogdump (pymavlink's own tool) reads it too
    out = subprocess.run([str(VENV_BIN / "mavlogdump.py"), "--types", "ATTITUDE_QUATERNION", str(log)],
                         capture_output=True, text=True, timeout=60, env={**os.environ, "MAVLINK20": "1"})
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("ATTITUDE_QUATERNION") == 50


def test_plot_renders_every_figure_of_a_log(tmp_path):
    log = tmp_path / "flight.tlog"
    synthetic_flight(log)
    out = subprocess.run([str(VENV_BIN / "aerohook"), "plot", str(log), "--out", str(tmp_path / "fig")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    names = {Path(p).name for p in out.stdout.split()}
    assert names == {"attitude.png", "position.png", "velocity.png", "joints.png", "motors.png"}
    for n in names:
        data = (tmp_path / "fig" / n).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_plot_series_are_converted_back_to_enu(tmp_path):
    from aerohook.plots import load_series

    log = tmp_path / "flight.tlog"
    synthetic_flight(log, seconds=2.0)
    s = load_series(log)
    lp = s["LOCAL_POSITION_NED"]
    p = frames.ned_to_enu(np.stack([lp["x"], lp["y"], lp["z"]], axis=-1))
    np.testing.assert_allclose(p[:, 0], 0.2 * lp["time_boot_ms"] / 1e3, atol=1e-6)
    np.testing.assert_allclose(p[:, 2], 1.0 + 0.1 * lp["time_boot_ms"] / 1e3, atol=1e-6)


SENDER = r"""
import os, sys, time
os.environ["MAVLINK20"] = "1"
from aerohook.mavlink import dialect as mavlink_dialect
mavlink_dialect.load()
from pymavlink import mavutil
port, record = int(sys.argv[1]), sys.argv[2]
c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", dialect="aerohook", source_system=1)
with open(record, "w", buffering=1) as fh:
    k = 0
    while True:
        c.mav.heartbeat_send(2, 0, 0, k, 3, 3)
        fh.write(f"{time.time():.6f} {k}\n")
        k += 1
        time.sleep(0.01)
"""


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_kill_9_of_the_logger_loses_at_most_one_second(tmp_path):
    port = free_udp_port()
    log, record = tmp_path / "kill.tlog", tmp_path / "sent.txt"
    logger = subprocess.Popen([str(VENV_BIN / "aerohook"), "log", f"udpin:127.0.0.1:{port}", "--out", str(log),
                               "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    time.sleep(1.5)   # logger up and listening
    sender = subprocess.Popen([sys.executable, "-c", SENDER, str(port), str(record)])
    try:
        # 4 s of traffic, counted from the sender's first message (its start-up may be slow)
        deadline = time.time() + 60.0
        while time.time() < deadline and (not record.exists() or len(record.read_text().splitlines()) < 400):
            time.sleep(0.1)
        kill_time = time.time()
        logger.send_signal(signal.SIGKILL)
        logger.wait(timeout=10)
    finally:
        sender.kill()
        sender.wait(timeout=10)
    sent = [tuple(map(float, line.split())) for line in record.read_text().splitlines() if line.strip()]
    sent_before_kill = [int(k) for t, k in sent if t <= kill_time]
    logged = [m.custom_mode for m in read_messages(log, types=["HEARTBEAT"])]
    assert len(sent_before_kill) > 200 and logged, (len(sent_before_kill), len(logged))
    # every logged message is in order and the newest one is less than 1 s (100 messages) old at the kill
    assert logged == sorted(logged)
    assert sent_before_kill[-1] - logged[-1] <= 100
    # and nothing in between went missing (UDP on loopback does not drop at 100 Hz)
    assert len(logged) >= logged[-1] - logged[0] + 1 - 2


def test_frame_splitter_cuts_what_pymavlink_packs_at_any_chunking():
    from aerohook.mavlink.tlog import FrameSplitter

    d, m = mav()
    signed = d.MAVLink(None, srcSystem=1, srcComponent=1)
    signed.signing.secret_key = bytes(range(32))
    signed.signing.sign_outgoing = True
    frames_ = []
    rng = np.random.default_rng(7)
    for k in range(300):
        msg = [d.MAVLink_heartbeat_message(2, 0, 0, k, 3, 3),
               d.MAVLink_statustext_message(6, b"x" * int(rng.integers(1, 50))),
               d.MAVLink_ah_joint_state_message(k, [0.1, 0.2], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], 3, 3)][k % 3]
        sender = signed if k % 7 == 0 else m
        frames_.append(bytes(msg.pack(sender)))
        sender.seq = (sender.seq + 1) % 256
    stream = b"\x00\x11garbage" + b"".join(frames_)
    sp = FrameSplitter()
    got, pos = [], 0
    while pos < len(stream):
        step = int(rng.integers(1, 40))
        got += sp.feed(stream[pos:pos + step])
        pos += step
    assert got == frames_ and sp.skipped == len(b"\x00\x11garbage")
    # each piece is a frame pymavlink accepts (CRC; signed ones carry their 13 signature bytes)
    rx = d.MAVLink(None)
    assert all(rx.decode(bytearray(f)) is not None for f in got)
