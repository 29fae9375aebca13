"""The SITL firmware process with its telemetry link on UDP: a pymavlink ground
station and MAVProxy connect unchanged; the radio byte budget at 9600 baud; the
GCS-loss failsafe end to end. The SITL runs faster than real time where it can."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from collections import defaultdict
from pathlib import Path

import pytest

from helpers.net import free_port
from helpers.mav_helpers import D, bytewise_int, int_from_bytewise, tunables
from aerohook.mavlink import dialect as mavlink_dialect
from aerohook.gcs.modes import ah_mode

RADIO_BYTES_PER_S = 9600 / 10  # 8N1


class Sitl:
    def __init__(self, binary: Path, *args: str):
        self.port = free_port()
        self.proc = subprocess.Popen([str(binary), "--port", str(self.port), *args], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)

    def connect(self):
        """A pymavlink GCS on the SITL port, once the vehicle answers (the process may
        still be starting: announce ourselves until its HEARTBEAT comes back)."""
        m = mavlink_dialect.connect(f"udpout:127.0.0.1:{self.port}", source_system=255, source_component=190)
        end = time.time() + 15
        while time.time() < end:
            m.mav.heartbeat_send(D.MAV_TYPE_GCS, D.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.3)
            if hb is not None and hb.get_srcSystem() == 1:
                return m
        raise AssertionError("the SITL did not answer on its UDP port")

    def stop(self, timeout: float = 20.0) -> str:
        try:
            out, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate()
            raise
        return out + err


class Heartbeats:
    """GCS heartbeats from a thread, as a ground station sends them."""

    def __init__(self, master, hz: float = 2.0):
        self.master, self.period, self.run = master, 1.0 / hz, True
        self.lock = threading.Lock()
        self.t = threading.Thread(target=self._loop, daemon=True)
        self.t.start()

    def _loop(self):
        while self.run:
            with self.lock:
                self.master.mav.heartbeat_send(D.MAV_TYPE_GCS, D.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            time.sleep(self.period)

    def stop(self):
        self.run = False
        self.t.join()


def wait(master, types, cond=lambda m: True, timeout: float = 5.0):
    end = time.time() + timeout
    while time.time() < end:
        m = master.recv_match(type=types, blocking=True, timeout=0.2)
        if m is not None and cond(m):
            return m
    return None


def command(master, lock, cmd: int, *p: float) -> int:
    with lock:
        master.mav.command_long_send(1, 1, cmd, 0, *(list(p) + [0.0] * (7 - len(p))))
    ack = wait(master, "COMMAND_ACK", lambda m: m.command == cmd)
    assert ack is not None, f"no COMMAND_ACK for {cmd}"
    return ack.result


def test_pymavlink_client_heartbeat_params_set_arm_disarm(sitl_bin):
    sitl = Sitl(sitl_bin, "--duration", "40", "--speed", "1")
    m = sitl.connect()
    hb = Heartbeats(m)
    try:
        h = wait(m, "HEARTBEAT", lambda x: x.get_srcSystem() == 1)
        assert h is not None and h.type == D.MAV_TYPE_QUADROTOR and h.autopilot == D.MAV_AUTOPILOT_GENERIC
        with hb.lock:
            m.mav.param_request_list_send(1, 1)
        got = {}
        end = time.time() + 10
        while time.time() < end and (not got or len(got) < next(iter(got.values())).param_count):
            p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
            if p is not None:
                got[p.param_index] = p
        table = tunables()
        assert sorted(got) == list(range(len(table)))
        assert [got[i].param_id for i in range(len(table))] == [t["name"] for t in table]
        with hb.lock:
            m.mav.param_set_send(1, 1, b"FS_GCS_LAND_S", 20.0, D.MAV_PARAM_TYPE_REAL32)
        v = wait(m, "PARAM_VALUE", lambda x: x.param_id == "FS_GCS_LAND_S")
        assert v is not None and v.param_value == pytest.approx(20.0)
        with hb.lock:
            m.mav.param_set_send(1, 1, b"FS_GCS_LAND_S", 1000.0, D.MAV_PARAM_TYPE_REAL32)
        got = {}
        end = time.time() + 5
        while time.time() < end and len(got) < 2:
            x = m.recv_match(type=["PARAM_VALUE", "STATUSTEXT"], blocking=True, timeout=0.2)
            if x is not None and (getattr(x, "param_id", "") == "FS_GCS_LAND_S" or "FS_GCS_LAND_S" in getattr(x, "text", "")):
                got[x.get_type()] = x
        assert got["PARAM_VALUE"].param_value == pytest.approx(20.0)  # refused: the unchanged value echoed
        assert "out of range" in got["STATUSTEXT"].text  # and why
        with hb.lock:
            m.mav.param_set_send(1, 1, b"RADIO_BAUD", bytewise_int(9600, D.MAV_PARAM_TYPE_INT32), D.MAV_PARAM_TYPE_INT32)
        v = wait(m, "PARAM_VALUE", lambda x: x.param_id == "RADIO_BAUD")
        assert int_from_bytewise(v.param_value, v.param_type) == 9600
        assert command(m, hb.lock, D.MAV_CMD_COMPONENT_ARM_DISARM, 1.0) == D.MAV_RESULT_ACCEPTED
        assert wait(m, "HEARTBEAT", lambda x: x.get_srcSystem() == 1 and x.base_mode & D.MAV_MODE_FLAG_SAFETY_ARMED)
        # on the bench (standing, props off) the vehicle is landed: a plain disarm is accepted
        assert command(m, hb.lock, D.MAV_CMD_COMPONENT_ARM_DISARM, 0.0) == D.MAV_RESULT_ACCEPTED
        assert wait(m, "HEARTBEAT",
                    lambda x: x.get_srcSystem() == 1 and not x.base_mode & D.MAV_MODE_FLAG_SAFETY_ARMED)
    finally:
        hb.stop()
        sitl.proc.terminate()
        sitl.stop()


def test_mavproxy_sees_vehicle_and_parameters(sitl_bin, tmp_path):
    sitl = Sitl(sitl_bin, "--duration", "40", "--speed", "1")
    mp = subprocess.Popen([sys.executable, str(Path(sys.executable).parent / "mavproxy.py"),
                           f"--master=udpout:127.0.0.1:{sitl.port}", "--non-interactive",
                           f"--state-basedir={tmp_path}", "--cmd=set param_ftp 0"],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=tmp_path,
                          env={**os.environ, "PYTHONUNBUFFERED": "1"})
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(mp.stdout.readline, "")), daemon=True)
    reader.start()
    try:
        end = time.time() + 30
        while time.time() < end and not any("Saved" in ln and "parameters" in ln for ln in lines):
            time.sleep(0.2)
    finally:
        mp.terminate()
        try:
            mp.wait(timeout=10)
        except subprocess.TimeoutExpired:
            mp.kill()
        sitl.proc.terminate()
        sitl.stop()
    text = "".join(lines)
    assert "Detected vehicle 1:1" in text, text
    n = len(tunables())
    assert f"Received {n} parameters" in text, text
    saved = dict(ln.split()[:2] for ln in (tmp_path / "mav.parm").read_text().splitlines() if ln.strip())
    for t in tunables():
        assert t["name"] in saved
        if t["type"] == "real32":
            # MAVProxy's parameter file writes %f: six decimals
            assert float(saved[t["name"]]) == pytest.approx(t["default"], rel=1e-6, abs=5e-7)


def tlog_frames(path: Path):
    """(time_s, message, bytes) for every frame of a tlog, decoded by pymavlink."""
    mod = mavlink_dialect.load()
    raw = path.read_bytes()
    mav = mod.MAVLink(None)
    out, k = [], 0
    while k < len(raw):
        t_us = int.from_bytes(raw[k:k + 8], "big")
        k += 8
        length = raw[k + 1] + 12 + (13 if raw[k + 2] & 1 else 0)
        frame = raw[k:k + length]
        k += length
        msgs = mav.parse_buffer(frame)
        assert msgs and len(msgs) == 1 and msgs[0].get_type() != "BAD_DATA", frame.hex()
        out.append((t_us * 1e-6, msgs[0], length))
    return out


def test_radio_link_budget_at_9600_baud(sitl_bin, tmp_path, capsys):
    # default telemetry, nobody listening: 60 simulated seconds flat out
    tl, st = tmp_path / "radio.tlog", tmp_path / "stats.json"
    p = subprocess.run([str(sitl_bin), "--port", str(free_port()), "--baud", "9600", "--duration", "60", "--speed", "0",
                        "--tlog", str(tl), "--stats", str(st)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr
    frames = tlog_frames(tl)
    per_msg: dict[str, int] = defaultdict(int)
    for _, m, n in frames:
        per_msg[m.get_type()] += n
    total = sum(per_msg.values())
    stats = json.loads(st.read_text())["links"][0]
    assert stats["uart_overflows"] == 0 and stats["tx_overflows"] == 0
    assert total / (60 * RADIO_BYTES_PER_S) < 0.95
    hb_t = [t for t, m, _ in frames if m.get_type() == "HEARTBEAT"]
    assert len(hb_t) >= 59 and max(b - a for a, b in zip(hb_t, hb_t[1:])) < 1.1
    with capsys.disabled():
        print(f"\nradio at 9600 baud, default rates: {total / 60:.1f} B/s = {100 * total / 60 / RADIO_BYTES_PER_S:.1f} % of "
              f"{RADIO_BYTES_PER_S:.0f} B/s")
        for name, b in sorted(per_msg.items(), key=lambda kv: -kv[1]):
            print(f"  {name:22s} {b / 60:7.1f} B/s")

    # the same link under load: a ground station downloading the parameter list over and
    # over while telemetry streams, 60 simulated s at 10x real time
    tl2, st2 = tmp_path / "busy.tlog", tmp_path / "busy.json"
    sitl = Sitl(sitl_bin, "--baud", "9600", "--duration", "60", "--speed", "10", "--tlog", str(tl2), "--stats", str(st2))
    m = sitl.connect()
    hb = Heartbeats(m, hz=10.0)
    try:
        end = time.time() + 6.5
        while time.time() < end and sitl.proc.poll() is None:
            with hb.lock:
                m.mav.param_request_list_send(1, 1)
            time.sleep(0.25)
    finally:
        hb.stop()
        sitl.stop()
    frames = tlog_frames(tl2)
    stats = json.loads(st2.read_text())["links"][0]
    assert stats["uart_overflows"] == 0 and stats["tx_overflows"] == 0
    total = sum(n for _, _, n in frames)
    util = total / (60 * RADIO_BYTES_PER_S)
    n_params = sum(1 for _, msg, _ in frames if msg.get_type() == "PARAM_VALUE")
    assert n_params > 3 * len(tunables())  # the budget really was contested
    assert util < 0.95
    hb_t = [t for t, msg, _ in frames if msg.get_type() == "HEARTBEAT"]
    gaps = [b - a for a, b in zip(hb_t, hb_t[1:])]
    assert len(hb_t) >= 59 and max(gaps) < 1.5  # HEARTBEAT never starved
    # the frames leave no faster than the wire carries them (1 ms loop quantisation)
    for (t0, _, _), (t1, _, n1) in zip(frames, frames[1:]):
        assert t1 - t0 >= n1 / RADIO_BYTES_PER_S - 0.0011
    with capsys.disabled():
        print(f"radio under parameter-list load: {100 * util:.1f} %, {n_params} PARAM_VALUE, "
              f"max HEARTBEAT gap {max(gaps):.3f} s, deferred {stats['tx_deferred']}")


def test_gcs_heartbeat_loss_hold_then_land(sitl_bin):
    # the USB-like link streams ATTITUDE_QUATERNION at 100 Hz: its time_boot_ms is the SITL's clock
    # paced at the wall clock: a busy machine that stalls the test's heartbeat thread for
    # 0.5 s must not look like a 2 s GCS loss (at 4x speed it did)
    sitl = Sitl(sitl_bin, "--link", "usb", "--duration", "60", "--speed", "1")
    m = sitl.connect()
    hb = Heartbeats(m, hz=20.0)
    clock = {"t": 0.0}

    def track(msg):
        if msg.get_type() == "ATTITUDE_QUATERNION":
            clock["t"] = msg.time_boot_ms * 1e-3
        return True

    try:
        assert wait(m, "HEARTBEAT", lambda x: x.get_srcSystem() == 1)
        for name, value in (("FS_GCS_HOLD_S", 2.0), ("FS_GCS_LAND_S", 5.0)):
            with hb.lock:
                m.mav.param_set_send(1, 1, name.encode(), value, D.MAV_PARAM_TYPE_REAL32)
            assert wait(m, "PARAM_VALUE", lambda x: x.param_id == name and abs(x.param_value - value) < 1e-6)
        assert command(m, hb.lock, D.MAV_CMD_COMPONENT_ARM_DISARM, 1.0) == D.MAV_RESULT_ACCEPTED
        wait(m, "ATTITUDE_QUATERNION", track)
        hb.stop()
        t_stop = clock["t"]
        seen: dict[int, float] = {}
        texts = []
        end = time.time() + 15
        while time.time() < end and D.AH_MODE_LAND not in seen:
            msg = m.recv_match(type=["HEARTBEAT", "ATTITUDE_QUATERNION", "STATUSTEXT"], blocking=True, timeout=0.5)
            if msg is None:
                continue
            track(msg)
            if msg.get_type() == "HEARTBEAT" and msg.get_srcSystem() == 1:
                seen.setdefault(ah_mode(msg.custom_mode), clock["t"] - t_stop)  # either numbering
                assert msg.base_mode & D.MAV_MODE_FLAG_SAFETY_ARMED
            if msg.get_type() == "STATUSTEXT":
                texts.append(msg.text)
        # the last GCS heartbeat arrived at most one heartbeat period (0.05 s) before t_stop;
        # each stage shows in the next 1 Hz HEARTBEAT
        assert D.AH_MODE_HOLD in seen and D.AH_MODE_LAND in seen, seen
        assert 2.0 - 0.25 <= seen[D.AH_MODE_HOLD] <= 2.0 + 1.1
        assert 5.0 - 0.25 <= seen[D.AH_MODE_LAND] <= 5.0 + 1.1
        assert seen[D.AH_MODE_HOLD] < seen[D.AH_MODE_LAND]
        assert any("GCS lost, HOLD" in t for t in texts) and any("GCS lost, LAND" in t for t in texts)
    finally:
        hb.run = False
        sitl.proc.terminate()
        sitl.stop()


def test_out_address_reaches_a_listening_ground_station(sitl_bin):
    # QGroundControl listens on UDP 14550 and waits for the vehicle to talk first
    listener = mavlink_dialect.connect("udpin:127.0.0.1:0")
    port = listener.port.getsockname()[1]
    sitl = Sitl(sitl_bin, "--out", f"127.0.0.1:{port}", "--duration", "10", "--speed", "2")
    try:
        hb = wait(listener, "HEARTBEAT", lambda x: x.get_srcSystem() == 1, timeout=5)
        assert hb is not None and hb.type == D.MAV_TYPE_QUADROTOR
    finally:
        sitl.proc.terminate()
        sitl.stop()


def test_parameters_persist_in_the_sitl_store_and_survive_reboot(sitl_bin, tmp_path):
    store = tmp_path / "params.bin"

    def read_param(m, lock, name):
        with lock:
            m.mav.param_request_read_send(1, 1, name.encode(), -1)
        v = wait(m, "PARAM_VALUE", lambda x: x.param_id == name)
        assert v is not None
        return v.param_value

    sitl = Sitl(sitl_bin, "--link", "usb", "--params", str(store), "--duration", "30", "--speed", "1")
    m = sitl.connect()
    hb = Heartbeats(m, hz=5)
    try:
        assert wait(m, "HEARTBEAT", lambda x: x.get_srcSystem() == 1)
        with hb.lock:
            m.mav.param_set_send(1, 1, b"TEL_ATT_HZ", 7.0, D.MAV_PARAM_TYPE_REAL32)
        assert wait(m, "PARAM_VALUE", lambda x: x.param_id == "TEL_ATT_HZ" and x.param_value == 7.0)
        assert command(m, hb.lock, D.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1.0) == D.MAV_RESULT_ACCEPTED
        # the rebuilt firmware's boot report names where its parameters came from
        assert wait(m, "STATUSTEXT", lambda x: "params loaded from EEPROM" in x.text)
        assert read_param(m, hb.lock, "TEL_ATT_HZ") == pytest.approx(7.0)
    finally:
        hb.stop()
        sitl.proc.terminate()
        sitl.stop()
    # one flipped bit in the store: the CRC fails and the defaults come back
    raw = bytearray(store.read_bytes())
    raw[30] ^= 0x10
    store.write_bytes(bytes(raw))
    sitl = Sitl(sitl_bin, "--link", "usb", "--params", str(store), "--duration", "30", "--speed", "1")
    m = sitl.connect()
    hb = Heartbeats(m, hz=5)
    try:
        assert wait(m, "HEARTBEAT", lambda x: x.get_srcSystem() == 1)
        assert read_param(m, hb.lock, "TEL_ATT_HZ") == pytest.approx(4.0)  # the params.toml default
    finally:
        hb.stop()
        sitl.proc.terminate()
        sitl.stop()


def test_hil_lockstep_over_usb(sitl_bin):
    sitl = Sitl(sitl_bin, "--link", "usb", "--duration", "1000", "--speed", "1")
    m = sitl.connect()
    try:
        m.mav.heartbeat_send(D.MAV_TYPE_GCS, D.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        assert wait(m, "HEARTBEAT", lambda x: x.get_srcSystem() == 1)
        m.mav.param_set_send(1, 1, b"HIL_ENABLE", bytewise_int(1, D.MAV_PARAM_TYPE_UINT8), D.MAV_PARAM_TYPE_UINT8)
        assert wait(m, "PARAM_VALUE", lambda x: x.param_id == "HIL_ENABLE")
        t0 = 50_000_000
        clock_ns: dict[int, int] = {}

        def step(k: int, sync: bool = False):
            t = t0 + 4000 * k  # 250 Hz sensor frames
            if sync:  # MAVLink TIMESYNC request (tc1 = 0): the answer's tc1 is the firmware's clock [ns]
                m.mav.timesync_send(0, k + 1)
            m.mav.hil_sensor_send(t, 0.0, 0.0, -9.81, 0.0, 0.0, 1.0, 0.2, 0.0, 0.4, 1013.0, 0.0, 0.0, 20.0, 0x1FFF, 0)
            reply = None
            end = time.time() + 2
            while time.time() < end and (reply is None or (sync and k not in clock_ns)):
                x = m.recv_match(type=["HIL_ACTUATOR_CONTROLS", "TIMESYNC"], blocking=True, timeout=0.2)
                if x is not None and x.get_type() == "TIMESYNC":
                    if x.tc1 != 0 and x.ts1 == k + 1:
                        clock_ns[k] = x.tc1
                elif x is not None and x.time_usec == t:
                    reply = x
            assert reply is not None, f"no HIL_ACTUATOR_CONTROLS for time_usec {t}"
            assert not sync or k in clock_ns, f"no TIMESYNC answer with HIL frame {k}"
            return reply

        for k in range(60):
            reply = step(k, sync=k in (1, 59))
            assert reply.flags & D.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP and reply.mode & D.MAV_MODE_FLAG_HIL_ENABLED
            assert not reply.mode & D.MAV_MODE_FLAG_SAFETY_ARMED
            assert all(c == 0.0 for c in reply.controls[:4])  # disarmed: the ESC pins at their minimum pulse
        # the firmware's clock moved by exactly the simulator's time (58 x 4 ms), however long
        # the exchange took on the wall clock (each answer comes from the pass at the start of
        # its period; the bus transfers before it vary by microseconds)
        assert abs((clock_ns[59] - clock_ns[1]) * 1e-6 - 58 * 4) < 0.2
        # no sensor frames for 0.3 s of wall time: the firmware's time stands still, so the
        # next frames carry it on from where it stopped (at real time it would be +300 ms)
        time.sleep(0.3)
        for k in range(60, 66):
            step(k, sync=k == 65)
        assert abs((clock_ns[65] - clock_ns[59]) * 1e-6 - 6 * 4) < 0.2
    finally:
        sitl.proc.terminate()
        sitl.stop()
