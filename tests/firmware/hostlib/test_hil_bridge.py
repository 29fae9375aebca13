"""The HIL bridge (aerohook.sim.hil) end to end against the SITL firmware over a pty
pair: the SITL holds the master (``--serial fd:N``), the bridge opens the slave by
its path with pyserial (termios, a byte stream, the real serial code path).
Lockstep is checked from the tlog the bridge writes, read back with pymavlink; the
effect of the firmware's outputs on the plant against the first-order rotor law
(eq 3.24, eq 7.2) and the static force balance, with the constants read from
params.toml by tomllib."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from aerohook.mavlink import dialect as mavlink_dialect
from aerohook.sim.hil import HilBridge, HilConfig, HilError, HilLinkLost, open_port
from helpers.sitl_pty import SitlOnPty

D = mavlink_dialect.load()
ROOT = Path(__file__).resolve().parents[3]
AEROHOOK = str(Path(sys.executable).parent / "aerohook")
with open(ROOT / "host" / "aerohook" / "data" / "params.toml", "rb") as _fh:
    PRM = tomllib.load(_fh)
G = PRM["gravity"]
MASS = sum(b["mass"] for b in PRM["bodies"])
K_R, K_T, LAG = PRM["rotors"]["k_r"], PRM["rotors"]["k_t"], PRM["rotors"]["lag"]


def tlog_messages(path: Path) -> list:
    m = mavlink_dialect.connect(str(path))
    out = []
    while (x := m.recv_match()) is not None:
        out.append(x)
    return out


def test_lockstep_10000_steps_and_the_outputs_move_the_plant(sitl_bin, tmp_path):
    sitl = SitlOnPty(sitl_bin)
    n, arm_k = 10_000, 2_000
    snaps: dict[int, object] = {}
    try:
        # a 1 s answer deadline: a miss would take a scheduler stall of a second on this
        # shared machine, not a slow step
        b = HilBridge(HilConfig(port=sitl.path, rate_hz=1000.0, out=tmp_path, seed=3, step_timeout_s=1.0))
        b.connect()

        def on_step(br: HilBridge, k: int) -> None:
            if k in (arm_k - 1, n - 1):
                snaps[k] = br.truth
            if k == arm_k:
                br.arm()

        s = b.run(steps=n, on_step=on_step)
        history = list(b.history)
        acks = list(b.acks)
        final = b.truth
        b.close()
    finally:
        out = sitl.stop()
    assert "sitl:" in out, out
    # lockstep held: every step answered in time, none late. A step can only be missed
    # when this shared machine stalls the process for longer than the 1 s deadline; such
    # a step is counted, never silently used, so allow at most 3 in 10,000 (seen: 0 on an
    # idle machine, 1 with four test suites competing for the two cores)
    assert s["steps"] == n and s["answered"] + s["missed_steps"] == n, s
    assert s["missed_steps"] <= 3 and s["late_replies"] <= s["missed_steps"], s
    assert s["rtt_ms"]["median"] > 0 and s["rtt_ms"]["p99"] >= s["rtt_ms"]["median"]
    assert json.loads((tmp_path / "hil_summary.json").read_text())["steps"] == n

    # from the tlog, parsed again by pymavlink: each HIL_ACTUATOR_CONTROLS carries the
    # time_usec of the HIL_SENSOR sent just before it, with the LOCKSTEP flag
    msgs = tlog_messages(tmp_path / "hil.tlog")
    sensors = [m.time_usec for m in msgs if m.get_type() == "HIL_SENSOR"]
    joints = [m.time_usec for m in msgs if m.get_type() == "AH_HIL_JOINT_SENSOR"]
    assert len(sensors) == n and joints == sensors
    assert np.all(np.diff(sensors) == 1000)  # the simulator's clock: 1 kHz steps
    last_sensor, answered = None, []
    for m in msgs:
        if m.get_type() == "HIL_SENSOR":
            last_sensor = m.time_usec
        elif m.get_type() == "HIL_ACTUATOR_CONTROLS":
            assert m.time_usec == last_sensor
            assert m.flags & D.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP and m.mode & D.MAV_MODE_FLAG_HIL_ENABLED
            answered.append(m.time_usec)
    assert len(answered) == n - s["missed_steps"] and set(answered) <= set(sensors)
    i0 = next(i for i, m in enumerate(msgs) if m.get_type() == "HIL_ACTUATOR_CONTROLS")
    # FRD at the boundary: standing level, the accelerometer's z reads -g (MAVLink's
    # convention), both in what we sent and in the firmware's own HIGHRES_IMU
    sent_z = [m.zacc for m in msgs if m.get_type() == "HIL_SENSOR"]
    fw_z = [m.zacc for m in msgs[i0:] if m.get_type() == "HIGHRES_IMU"]
    assert np.median(sent_z[:arm_k]) == pytest.approx(-G, rel=5e-3)
    assert np.median(fw_z) == pytest.approx(-G, rel=5e-3)
    # the firmware's clock followed ours, not the wall clock: its telemetry time spans
    # the simulated 10 s (one 10 ms telemetry period of slack at either end)
    boot_ms = [m.time_boot_ms for m in msgs[i0:] if m.get_type() == "ATTITUDE_QUATERNION"]
    assert abs((boot_ms[-1] - boot_ms[0]) - (n - 1)) <= 20, (boot_ms[0], boot_ms[-1], s["wall_s"])

    # arming over the HIL link: accepted; disarmed the firmware commands nothing, armed
    # its motor outputs are on
    assert any(a.command == D.MAV_CMD_COMPONENT_ARM_DISARM and a.result == D.MAV_RESULT_ACCEPTED for a in acks)
    ctl = np.array([c[:4] for _, c in history])
    assert np.all(ctl[:arm_k] == 0.0)
    assert np.all(ctl[-1000:] > 0.0)
    # the plant followed those outputs: rotor speed = first-order lag (eq 7.2, time
    # constant `lag`) of k_r * throttle % (eq 3.24), integrated here in closed form per
    # step from the controls the firmware sent
    w = np.zeros(4)
    decay = math.exp(-1e-3 / LAG)
    for _, c in history:
        w_cmd = K_R * 100.0 * np.clip(c[:4], 0.0, 1.0)
        w = w_cmd + (w - w_cmd) * decay
    np.testing.assert_allclose(final.rotor_w, w, rtol=1e-6, atol=1e-6)
    # disarmed on its legs: the ground carries the whole weight
    before = snaps[arm_k - 1]
    assert np.all(before.rotor_w == 0.0)
    assert before.contact_force_W[2] == pytest.approx(MASS * G, rel=2e-3)
    # armed, still at rest on the ground (idle throttle): ground force + thrust = weight
    after = snaps[n - 1]
    thrust = K_T * float(np.sum(after.rotor_w ** 2))
    assert thrust > 0.1
    if np.all(after.foot_contact) and np.linalg.norm(after.nu) < 1e-3:
        assert after.contact_force_W[2] + thrust == pytest.approx(MASS * G, rel=2e-3)


def test_a_vanished_firmware_is_reported_not_hung(sitl_bin, tmp_path):
    sitl = SitlOnPty(sitl_bin)
    try:
        b = HilBridge(HilConfig(port=sitl.path, out=tmp_path, lost_after_s=1.0))
        b.connect()

        def on_step(br: HilBridge, k: int) -> None:
            if k == 1500:
                sitl.proc.kill()
                sitl.proc.wait()

        t0 = time.monotonic()
        with pytest.raises(HilLinkLost) as exc:
            b.run(steps=100_000, on_step=on_step)
        took = time.monotonic() - t0
        b.close()
    finally:
        sitl.stop()
    assert took < 10.0
    assert "firmware" in str(exc.value)
    s = json.loads((tmp_path / "hil_summary.json").read_text())
    assert s["stopped"].startswith("link lost")
    assert 1500 <= s["steps"] <= 1500 + 1000 and s["answered"] == 1500
    assert s["missed_steps"] == s["steps"] - 1500


def test_a_stalled_firmware_costs_counted_missed_steps_then_is_declared_lost(sitl_bin, tmp_path):
    sitl = SitlOnPty(sitl_bin)
    try:
        b = HilBridge(HilConfig(port=sitl.path, step_timeout_s=0.2, lost_after_s=1.5))
        b.connect()

        def on_step(br: HilBridge, k: int) -> None:
            if k == 500:  # a 0.7 s stall (shorter than lost_after_s): missed steps, then lockstep again
                sitl.proc.send_signal(signal.SIGSTOP)
                threading.Timer(0.7, sitl.proc.send_signal, (signal.SIGCONT,)).start()
            if k == 1500:  # stalled for good
                sitl.proc.send_signal(signal.SIGSTOP)

        t0 = time.monotonic()
        with pytest.raises(HilLinkLost, match="stopped answering"):
            b.run(steps=100_000, on_step=on_step)
        took = time.monotonic() - t0
        st = b.stats
        b.close()
    finally:
        sitl.proc.send_signal(signal.SIGCONT)
        sitl.stop()
    assert took < 15.0
    # first stall: about 0.7 s / 0.2 s steps missed; the second: until 1.5 s of silence
    missed_first = 1500 - len(st.rtt_s)  # steps before the second stall that got no answer in time
    assert 2 <= missed_first <= 5
    assert st.steps - 1500 == st.missed - missed_first >= 7  # every later step counted missed
    # on waking up the firmware reads the queued sensor frames at once and answers the
    # newest (time_usec is the clock): stale answers, if any, are counted and unused
    assert st.late <= missed_first


def test_clear_errors_missing_busy_silent_and_wrong_baud(tmp_path):
    with pytest.raises(HilError, match="does not exist"):
        HilBridge(HilConfig(port=str(tmp_path / "ttyACM9")))
    master, slave = os.openpty()
    path = os.ttyname(slave)
    try:
        first = open_port(path, 921600)
        with pytest.raises(HilError, match="busy"):
            open_port(path, 921600)
        first.close()
        # nothing on the other end: no heartbeat (timeout shortened from 5 s)
        b = HilBridge(HilConfig(port=path, heartbeat_timeout_s=1.0))
        with pytest.raises(HilError, match="no heartbeat"):
            b.connect()
        # bytes at the wrong baud rate look like noise: said so
        run = True

        def noise() -> None:
            rng = np.random.default_rng(1)
            while run:
                os.write(master, rng.integers(0, 256, 200, dtype=np.uint8).tobytes())
                time.sleep(0.01)

        t = threading.Thread(target=noise, daemon=True)
        t.start()
        try:
            with pytest.raises(HilError, match="wrong baud"):
                b.connect()
        finally:
            run = False
            t.join()
        b.close()
    finally:
        os.close(master)
        os.close(slave)


def test_cli_hil_against_sitl(sitl_bin, tmp_path):
    sitl = SitlOnPty(sitl_bin)
    try:
        proc = subprocess.run([AEROHOOK, "hil", "--port", sitl.path, "--duration", "1", "--arm-at", "0.5",
                               "--out", str(tmp_path), "--no-progress", "--step-timeout", "1"], capture_output=True, text=True, timeout=60)
    finally:
        sitl.stop()
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "steps/s" in proc.stdout and "missed 0" in proc.stdout
    s = json.loads((tmp_path / "hil_summary.json").read_text())
    assert s["steps"] == 1000 and s["missed_steps"] == 0
    types = {m.get_type() for m in tlog_messages(tmp_path / "hil.tlog")}
    assert {"HEARTBEAT", "PARAM_VALUE", "HIL_SENSOR", "HIL_ACTUATOR_CONTROLS", "COMMAND_ACK"} <= types
    assert s["final"]["throttle_pct"][0] > 0.0  # armed at 0.5 s: the outputs reached the plant
