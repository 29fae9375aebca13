"""`aerohook gcs --serve`: the ground station's link to the vehicle (here the flying
SITL, `aerohook sim --idle --gcs udpout:...`) served to two pymavlink stations at
once, one on UDP and one on TCP: both get the vehicle's telemetry at the vehicle's
rates, both command it, and what the vehicle addresses to one station (COMMAND_ACK,
MISSION_COUNT) reaches that station only. The router's reading of where a frame is
addressed is checked against pymavlink's decoding of every message of the dialect
that has a target."""
from __future__ import annotations

import subprocess
import time

import pytest

from aerohook.mavlink import dialect as mavlink_dialect
from aerohook.gcs.router import frame_target
from flying_sitl import AEROHOOK, flying_sitl, free_port
from helpers.mav_helpers import tunables

D = mavlink_dialect.load()


def test_frame_target_matches_pymavlink_for_every_addressed_message():
    import random

    rng = random.Random(7)
    mav = D.MAVLink(None, srcSystem=1, srcComponent=1)
    n = 0
    for msgid, cls in sorted(D.mavlink_map.items()):
        if "target_system" not in cls.fieldnames:
            continue
        for tsys, tcomp in ((rng.randrange(1, 256), rng.randrange(0, 256)), (0, 0), (7, 0)):
            args = []
            alens = dict(zip(cls.ordered_fieldnames, cls.array_lengths))   # wire order
            for name, typ in zip(cls.fieldnames, cls.fieldtypes):
                alen = alens[name]
                if name == "target_system":
                    args.append(tsys)
                elif name == "target_component":
                    args.append(tcomp)
                elif typ == "char":
                    args.append(b"")
                elif alen:
                    args.append([0] * alen)
                else:
                    args.append(0)
            frame = cls(*args).pack(mav)                # MAVLink 2: trailing zeros truncated
            back = mav.decode(bytearray(frame))
            want = (back.target_system, getattr(back, "target_component", 0))
            assert frame_target(frame) == want, (cls.msgname, want)
            n += 1
    assert n > 100


def collect(conn, seconds: float, into: list) -> None:
    end = time.time() + seconds
    while time.time() < end:
        m = conn.recv_match(blocking=True, timeout=0.1)
        if m is not None and m.get_type() != "BAD_DATA":
            into.append((time.time(), m))


def test_two_stations_on_one_aerohook_gcs(make_target, tmp_path):
    make_target("fwlib")
    up, udp, tcp = free_port(), free_port(), free_port(__import__("socket").SOCK_STREAM)
    with flying_sitl(tmp_path / "sim", duration=600, gcs=(f"udpout:127.0.0.1:{up}",), pace=1.0):
        gcs = subprocess.Popen([AEROHOOK, "gcs", f"udpin:127.0.0.1:{up}", "--serve", f"udpin:127.0.0.1:{udp}",
                                "--serve", f"tcpin:127.0.0.1:{tcp}", "--no-log", "--duration", "120"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        try:
            a = b = None
            end = time.time() + 30
            while (a is None or b is None) and time.time() < end:   # both programs take a while to start
                try:
                    a = a or mavlink_dialect.connect(f"udpout:127.0.0.1:{udp}", source_system=201, source_component=190)
                    b = b or mavlink_dialect.connect(f"tcp:127.0.0.1:{tcp}", source_system=202, source_component=191)
                except OSError:
                    time.sleep(0.5)
            assert a is not None and b is not None
            for st in (a, b):
                hb, t_end = None, time.time() + 40
                while hb is None and time.time() < t_end:
                    st.mav.heartbeat_send(6, 8, 0, 0, 0)
                    m = st.recv_match(type="HEARTBEAT", blocking=True, timeout=1.0)
                    hb = m if m is not None and m.get_srcSystem() == 1 else None
                assert hb is not None, "a station hears no vehicle"
            # telemetry: 4 s of traffic read at both stations at once
            import threading

            got_a: list = []
            got_b: list = []
            readers = [threading.Thread(target=collect, args=(st, 4.0, got)) for st, got in ((a, got_a), (b, got_b))]
            for r in readers:
                r.start()
            for _ in range(4):
                a.mav.heartbeat_send(6, 8, 0, 0, 0)
                b.mav.heartbeat_send(6, 8, 0, 0, 0)
                time.sleep(1.0)
            for r in readers:
                r.join()
            usb_hz = {t["name"]: t["default"] for t in tunables()}["TEL_USB_HZ"]
            stamps, wall = [], []
            for got in (got_a, got_b):
                att = [m.time_boot_ms for _, m in got if m.get_type() == "ATTITUDE_QUATERNION"]
                assert len(att) > 50
                # the vehicle's clock: its USB stream rate, whatever pace the simulator keeps
                sim_hz = (len(att) - 1) / ((att[-1] - att[0]) * 1e-3)
                assert sim_hz == pytest.approx(usb_hz, rel=0.1)
                stamps.append(set(att))
                wall.append(len([1 for _, m in got if m.get_srcSystem() == 1]) / 4.0)
            common = stamps[0] & stamps[1]
            window = [t for t in stamps[0] | stamps[1] if max(min(stamps[0]), min(stamps[1])) <= t
                      <= min(max(stamps[0]), max(stamps[1]))]
            assert len(common) >= 0.95 * len(window)      # the same frames reach both (UDP may drop a few)
            print(f"\nmessages/s from the vehicle at the UDP station: {wall[0]:.0f}, at the TCP station: "
                  f"{wall[1]:.0f}; ATTITUDE_QUATERNION {usb_hz:g} Hz (vehicle clock) at both, "
                  f"{len(common)} of {len(window)} frames at both")
            # a's command: its ACK goes to a only
            ack, t_end = None, time.time() + 10
            seen_b: list = []
            while ack is None and time.time() < t_end:
                a.mav.command_long_send(1, 1, D.MAV_CMD_REQUEST_MESSAGE, 0, D.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                                        0, 0, 0, 0, 0, 0)
                m = a.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0)
                if m is not None and m.command == D.MAV_CMD_REQUEST_MESSAGE:
                    ack = m
                collect(b, 0.05, seen_b)
            assert ack is not None and (ack.target_system, ack.target_component) == (201, 190)
            assert ack.result == D.MAV_RESULT_ACCEPTED
            # b's mission download: MISSION_COUNT to b only; b can command (arm, then disarm)
            cnt, t_end = None, time.time() + 10
            while cnt is None and time.time() < t_end:
                b.mav.mission_request_list_send(1, 1, 0)
                cnt = b.recv_match(type="MISSION_COUNT", blocking=True, timeout=1.0)
                collect(a, 0.05, got_a)
            assert cnt is not None and (cnt.target_system, cnt.target_component) == (202, 191)
            collect(a, 0.5, got_a)
            collect(b, 0.5, seen_b)
            assert not [m for _, m in got_a if m.get_type() == "MISSION_COUNT"]
            assert not [m for _, m in seen_b if m.get_type() == "COMMAND_ACK" and m.target_system == 201]
            res, t_end = None, time.time() + 30
            while res != D.MAV_RESULT_ACCEPTED and time.time() < t_end:   # pre-arm: the estimator converges
                b.mav.command_long_send(1, 1, D.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
                m = b.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0)
                res = m.result if m is not None and m.command == D.MAV_CMD_COMPONENT_ARM_DISARM else res
                a.mav.heartbeat_send(6, 8, 0, 0, 0)
            assert res == D.MAV_RESULT_ACCEPTED
            hb, t_end = None, time.time() + 5   # a sees what b did
            while hb is None and time.time() < t_end:
                m = a.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
                hb = m if m is not None and m.get_srcSystem() == 1 and m.base_mode & 128 else None
            assert hb is not None, "a never saw the vehicle armed"
            b.mav.command_long_send(1, 1, D.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 21196, 0, 0, 0, 0, 0)
            a.close()
            b.close()
            assert gcs.poll() is None, gcs.stderr.read() if gcs.stderr else ""
        finally:
            gcs.kill()
            gcs.wait(timeout=10)


def test_serve_refuses_a_bad_endpoint(tmp_path):
    out = subprocess.run([AEROHOOK, "gcs", "udpin:127.0.0.1:1", "--serve", "udp:1:2", "--no-log", "--duration", "1"],
                         capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert out.returncode == 2 and "--serve" in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())   # nothing written
