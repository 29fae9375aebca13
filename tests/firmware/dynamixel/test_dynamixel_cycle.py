"""The firmware's XH430 chain driver against two simulated XH430-W210-R servos: set-up
into current control, then the 200 Hz cycle (SYNC_WRITE Goal Current + SYNC_READ
present state) at 4 Mbps for 2 simulated seconds, checked both ways against the
physical truth; then bus faults. Also: dynamixel-sdk as an independent master of the
servo simulator."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aerohook.servo.dxl_packet import FrameParser
from aerohook.sim.devices.fast_xh430 import FastServos
from aerohook.sim.devices.xh430_table import ITEMS

dxl_sdk = pytest.importorskip("dynamixel_sdk")

from helpers.dxl_sdk_port import CapturePort  # noqa: E402

K_M, IOTA = 1.402, -0.05          # SPEC: servo k_m, deadband offset iota
AMP = 2.69e-3                     # A per Goal/Present Current unit (XH430 e-Manual control table, Goal/Present Current)
RAD = 2 * math.pi / 4096          # rad per position count
RADS = 0.229 * 2 * math.pi / 60   # rad/s per velocity unit
STEP_US = 50


@pytest.fixture(scope="module")
def fw(make_target):
    make_target("fwlib")
    from aerohook.fw import dynamixel as fw_dynamixel
    return fw_dynamixel


def truth(t: float) -> tuple[np.ndarray, np.ndarray]:
    theta = np.array([0.8 * math.sin(2 * math.pi * 0.7 * t), -0.5 + 0.6 * math.sin(2 * math.pi * 1.3 * t + 0.4)])
    theta_dot = np.array([0.8 * 2 * math.pi * 0.7 * math.cos(2 * math.pi * 0.7 * t),
                          0.6 * 2 * math.pi * 1.3 * math.cos(2 * math.pi * 1.3 * t + 0.4)])
    return theta, theta_dot


def torque_cmd(t: float) -> np.ndarray:
    # crosses zero and the deadband, reaches beyond the current limit (648 units = 1.74 A)
    return np.array([2.8 * math.sin(2 * math.pi * 1.1 * t), 0.3 * math.cos(2 * math.pi * 2.3 * t)])


def expected_goal_units(tau: float) -> int:
    """Inverse of eqs 4.4/4.5 (symmetric deadband), in Goal Current units, clamped."""
    if tau == 0.0:
        return 0
    i = math.copysign((abs(tau) - IOTA) / K_M, tau)
    return int(max(-648, min(648, round(i / AMP))))


class Recorder(FastServos):
    """The C++ servo chain, noting what each servo held when a SYNC_READ reached it."""

    def __init__(self, ids, clock):
        super().__init__(ids)
        self.clock = clock
        self.reads: list[tuple[int, list[dict]]] = []
        self.writes: list[tuple[int, list[int]]] = []
        self._frames = FrameParser()
        self.sync_read_ids: list[list[int]] = []

    def transmit(self, data, byte_time_us):
        out = super().transmit(data, byte_time_us)
        for f in self._frames.feed(data):  # complete frames only: the servos have acted on them
            if f.crc_ok and f.inst == 0x83:  # sync write of Goal Current
                self.writes.append((self.clock(), [s.get("goal_current") for s in self.servos]))
            if f.crc_ok and f.inst == 0x82:
                self.sync_read_ids.append(list(f.params[4:]))
        if len(out) == len(self.servos) and len(self.servos) > 1:  # a sync read answered by all
            self.reads.append((self.clock(), [dict(pos=s.get("present_position"), vel=s.get("present_velocity"),
                                                   cur=s.get("present_current")) for s in self.servos]))
        return out


def run(fw, chain, bus, servos, t0_us: int, t1_us: int, commands=True, corrupt=None):
    """Sim loop: 1 kHz torque commands, joint truth every step, bytes exchanged."""
    t = t0_us
    while t < t1_us:
        ts = t * 1e-6
        theta, theta_dot = truth(ts)
        for k, s in enumerate(servos):
            s.set_joint(theta[k], theta_dot[k], time_s=ts)
        if commands and t % 1000 == 0:
            tau = torque_cmd(ts)
            for k in range(chain.n):
                chain.set_torque(k, tau[k], t)
        chain.step(t)
        sent = chain.take_wire()
        if sent:
            for start, data in bus.transmit(sent, chain.byte_time_us):
                chain.push_rx(corrupt(data) if corrupt else data, int(t + start))
        t += STEP_US
    return t


def setup_chain(fw, n_servos=2, baud=4_000_000):
    clock = {"t": 0}
    bus = Recorder(tuple(range(1, n_servos + 1)), lambda: clock["t"])
    servos = bus.servos
    chain = fw.Chain(tuple(range(1, n_servos + 1)), baud=baud, k_m=K_M, iota=IOTA)
    return servos, bus, chain, clock


def test_firmware_servo_model_is_the_parameter_file(fw):
    from aerohook import params
    servo = params.default().to_dict()["servo"]
    assert fw.vehicle_servo_model() == pytest.approx((servo["k_m"], servo["iota"]))
    assert (K_M, IOTA) == pytest.approx((servo["k_m"], servo["iota"]))


def test_setup_puts_servos_in_current_control(fw):
    servos, bus, chain, _ = setup_chain(fw)
    assert chain.phase == "setup"
    run(fw, chain, bus, servos, 0, 30_000, commands=False)
    assert chain.phase == "running"
    for k, s in enumerate(servos):
        assert s.get("operating_mode") == 0            # current control
        assert s.get("torque_enable") == 1
        assert s.get("return_delay_time") == 0         # answers without the factory 500 us wait
        assert chain.joint_raw(k)["model_number"] == 1010


def test_200hz_cycle_both_ways_for_two_seconds(fw):
    servos, bus, chain, clock = setup_chain(fw)
    t = run(fw, chain, bus, servos, 0, 30_000)
    assert chain.phase == "running"
    start_cycles = chain.stats()["cycles"]
    bus.reads.clear()
    checked = 0
    t_end = t + 2_000_000
    last_stamp = [chain.joint_raw(k)["stamp_us"] for k in range(2)]
    bus.writes.clear()
    while t < t_end:
        clock["t"] = t
        t = run(fw, chain, bus, servos, t, t + STEP_US)
        for k in range(2):
            raw = chain.joint_raw(k)
            if raw["stamp_us"] == last_stamp[k] or not bus.reads:
                continue
            last_stamp[k] = raw["stamp_us"]
            t_read, regs = bus.reads[-1]
            ts = t_read * 1e-6
            theta, theta_dot = truth(ts)
            j = chain.joint(k)
            # servo -> master: exactly the registers, and the truth within half an LSB
            assert raw["position"] == regs[k]["pos"] and raw["velocity"] == regs[k]["vel"]
            assert abs(j["position"] - theta[k]) <= 0.5 * RAD + 1e-12
            assert abs(j["velocity"] - theta_dot[k]) <= 0.5 * RADS + 1e-12
            assert j["current"] == pytest.approx(regs[k]["cur"] * AMP, abs=1e-12)
            assert j["voltage"] == pytest.approx(12.0) and j["temperature"] == pytest.approx(30.0)
            checked += 1
    # master -> servo: each SYNC_WRITE carries, for each servo, the last 1 kHz torque
    # command at the cycle start (the bytes reach the servo one or two sim steps later)
    # through eqs 4.4/4.5 in Goal Current units, exactly
    assert 399 <= len(bus.writes) <= 401
    nonzero = 0
    for t_arr, goals in bus.writes:
        candidates = {(t_arr - d) // 1000 * 1000 for d in (STEP_US, 2 * STEP_US, 3 * STEP_US)}
        ok = [any(expected_goal_units(torque_cmd(c * 1e-6)[k]) == goals[k] for c in candidates) for k in range(2)]
        assert all(ok), (t_arr, goals)
        nonzero += sum(1 for g in goals if g != 0)
    assert nonzero > 700
    cycles = chain.stats()["cycles"] - start_cycles
    st = chain.stats()
    assert 399 <= cycles <= 401, cycles
    assert checked >= 2 * 399
    assert st["timeouts"] == 0 and st["crc_errors"] == 0 and st["overruns"] == 0
    for k in range(2):
        assert chain.joint_raw(k)["healthy"] == 1


def test_goal_current_follows_torque_model(fw):
    """Steady torque commands: servo goal current and servo torque vs eqs 4.4/4.5."""
    servos, bus, chain, _ = setup_chain(fw)
    t = run(fw, chain, bus, servos, 0, 30_000, commands=False)
    for tau in (0.0, 0.02, -0.02, 0.05, 0.5, -0.5, 1.3, -2.0, 3.0, float("nan")):
        for k in range(2):
            chain.set_torque(k, tau if k == 0 else -tau, t)
        t = run(fw, chain, bus, servos, t, t + 12_000, commands=False)
        for k, s in enumerate(servos):
            cmd = tau if k == 0 else -tau
            want = 0 if math.isnan(cmd) else expected_goal_units(cmd)
            assert s.get("goal_current") == want, (tau, k)
            if not math.isnan(cmd) and 0 < abs(want) < 648:
                assert s.torque() == pytest.approx(cmd, abs=K_M * AMP)
            if want == 648:
                assert s.current_command() == pytest.approx(648 * AMP)


def test_command_timeout_zeroes_goal_current(fw):
    servos, bus, chain, _ = setup_chain(fw)
    t = run(fw, chain, bus, servos, 0, 30_000, commands=False)
    chain.set_torque(0, 1.0, t)
    chain.set_torque(1, 1.0, t)
    t = run(fw, chain, bus, servos, t, t + 20_000, commands=False)
    assert servos[0].get("goal_current") == expected_goal_units(1.0)
    t = run(fw, chain, bus, servos, t, t + 60_000, commands=False)  # > 50 ms without commands
    assert [s.get("goal_current") for s in servos] == [0, 0]


def test_missing_servo_and_recovery(fw):
    servos, bus, chain, _ = setup_chain(fw)
    t = run(fw, chain, bus, servos, 0, 30_000)
    servos[1].table[7] = 200  # unplugged: nobody answers ID 2 any more
    bus.sync_read_ids.clear()
    t = run(fw, chain, bus, servos, t, t + 20_000)
    # each cycle asks both, then retries the silent one alone
    assert bus.sync_read_ids[:2] == [[1, 2], [2]] and bus.sync_read_ids.count([2]) >= 3
    st = chain.stats()
    assert chain.joint_raw(1)["healthy"] == 0 and chain.joint_raw(1)["missed"] >= 3
    assert chain.joint_raw(0)["healthy"] == 1 and chain.joint_raw(0)["consecutive_missed"] == 0
    assert st["retries"] >= 3 and st["timeouts"] >= 3
    servos[1].table[7] = 2  # plugged in again
    t = run(fw, chain, bus, servos, t, t + 20_000)
    assert chain.joint_raw(1)["healthy"] == 1


def test_corrupted_replies_never_give_values(fw):
    """Every 3rd status packet gets a flipped bit: dropped (CRC), retried, never used."""
    servos, bus, chain, _ = setup_chain(fw)
    t = run(fw, chain, bus, servos, 0, 30_000)
    count = {"n": 0}

    def corrupt(data: bytes) -> bytes:
        count["n"] += 1
        if count["n"] % 3:
            return data
        b = bytearray(data)
        b[9 + count["n"] % (len(b) - 11)] ^= 0x10
        return bytes(b)

    t_end = t + 300_000
    while t < t_end:
        t = run(fw, chain, bus, servos, t, t + STEP_US, corrupt=corrupt)
        for k in range(2):
            raw = chain.joint_raw(k)
            # whatever the master holds is a real servo reading: within 2 cycles of motion of the truth
            theta, _ = truth(raw["stamp_us"] * 1e-6)
            if raw["good"]:
                assert abs(chain.joint(k)["position"] - theta[k]) < 0.05
    st = chain.stats()
    assert st["crc_errors"] >= 30 and st["retries"] >= 30


def test_hardware_error_alert_is_read(fw):
    servos, bus, chain, _ = setup_chain(fw)
    t = run(fw, chain, bus, servos, 0, 30_000)
    servos[1].inject_hardware_error(0x04)  # overheating
    t = run(fw, chain, bus, servos, t, t + 20_000)
    raw = chain.joint_raw(1)
    assert raw["error"] & 0x80 and raw["hardware_error"] == 0x04
    assert servos[1].current_command() == 0.0  # shut down: no torque
    assert chain.joint_raw(0)["hardware_error"] == 0


def test_baud_rates(fw):
    with pytest.raises(ValueError):
        fw.Chain((1, 2), baud=4_500_000)  # Teensy 4 LPUART cannot make it (i.MX RT1062 LPUART baud-rate generator)
    servos, bus, chain, _ = setup_chain(fw, baud=1_000_000)
    t = run(fw, chain, bus, servos, 0, 60_000)
    c0 = chain.stats()["cycles"]
    run(fw, chain, bus, servos, t, t + 100_000)
    assert 19 <= chain.stats()["cycles"] - c0 <= 21 and chain.stats()["timeouts"] == 0


# ---------------------------------------------------------------- the servo model vs dynamixel-sdk

def test_servo_model_answers_dynamixel_sdk(fw):
    bus = FastServos((1, 2))
    s1, s2 = bus.servos
    s1.set_joint(0.3, -1.0)
    s2.set_joint(-0.2, 0.5)
    port = CapturePort(bus)
    ph = dxl_sdk.PacketHandler(2.0)
    model, res, err = ph.ping(port, 1)
    assert (model, res, err) == (1010, dxl_sdk.COMM_SUCCESS, 0)
    pos, res, err = ph.read4ByteTxRx(port, 1, 132)
    assert res == dxl_sdk.COMM_SUCCESS and pos == 2048 + round(0.3 / RAD)
    # EEPROM is locked while torque is on: Access Error
    assert ph.write1ByteTxRx(port, 1, 64, 1) == (dxl_sdk.COMM_SUCCESS, 0)
    res, err = ph.write1ByteTxRx(port, 1, 11, 0)
    assert res == dxl_sdk.COMM_SUCCESS and err == 7 and s1.get("operating_mode") == 3
    # out of range value: Data Range Error; read-only item: Access Error
    assert ph.write1ByteTxRx(port, 1, 64, 5)[1] == 4
    assert ph.write2ByteTxRx(port, 1, 126, 5)[1] == 7
    assert ph.write1ByteTxRx(port, 2, 11, 0) == (dxl_sdk.COMM_SUCCESS, 0)
    # group sync write / read through the SDK's own group classes
    gsw = dxl_sdk.GroupSyncWrite(port, ph, 102, 2)
    gsw.addParam(1, [0x64, 0x00])
    gsw.addParam(2, [0x9C, 0xFF])
    assert ph.write1ByteTxRx(port, 1, 64, 0)[1] == 0 and ph.write1ByteTxRx(port, 1, 11, 0)[1] == 0
    for i in (1, 2):
        ph.write1ByteTxRx(port, i, 64, 1)
    assert gsw.txPacket() == dxl_sdk.COMM_SUCCESS
    assert s1.get("goal_current") == 100 and s2.get("goal_current") == -100
    s1.set_joint(0.3, -1.0)
    s2.set_joint(-0.2, 0.5)
    gsr = dxl_sdk.GroupSyncRead(port, ph, 126, 21)
    gsr.addParam(1)
    gsr.addParam(2)
    assert gsr.txRxPacket() == dxl_sdk.COMM_SUCCESS
    cur2 = gsr.getData(2, 126, 2)
    assert (cur2 - 65536 if cur2 > 32767 else cur2) == -100
    assert gsr.getData(1, 132, 4) == 2048 + round(0.3 / RAD)
    vel1 = gsr.getData(1, 128, 4)
    assert (vel1 - 2**32 if vel1 > 2**31 else vel1) == round(-1.0 / RADS)
    # bulk read (the e-manual example's items) and reboot
    gbr = dxl_sdk.GroupBulkRead(port, ph)
    gbr.addParam(1, 144, 2)
    gbr.addParam(2, 146, 1)
    assert gbr.txRxPacket() == dxl_sdk.COMM_SUCCESS
    assert gbr.getData(1, 144, 2) == 120 and gbr.getData(2, 146, 1) == 30
    assert ph.reboot(port, 1) == (dxl_sdk.COMM_SUCCESS, 0) and s1.get("torque_enable") == 0
    assert ITEMS["goal_current"].addr == 102


def test_simulator_over_a_pty_with_dynamixel_sdk():
    """A real serial path: dynamixel-sdk's PortHandler (pyserial) on one end of a pty,
    the simulated bus on the other, in real time."""
    import os
    import select
    import threading

    master_fd, slave_fd = os.openpty()
    bus = FastServos((1, 2))
    servos = bus.servos
    servos[0].set_joint(0.25, 0.0)
    servos[1].set_joint(-0.4, 0.0)
    stop = threading.Event()

    def serve():
        while not stop.is_set():
            ready, _, _ = select.select([master_fd], [], [], 0.01)
            if not ready:
                continue
            try:
                data = os.read(master_fd, 1024)
            except OSError:
                return
            for _start, reply in bus.transmit(data, 10.0):
                os.write(master_fd, reply)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    port = dxl_sdk.PortHandler(os.ttyname(slave_fd))
    try:
        assert port.openPort() and port.setBaudRate(1_000_000)
        ph = dxl_sdk.PacketHandler(2.0)

        def retry(fn):  # the SDK gives up after ~34 ms; a loaded CI machine may need another try
            for _ in range(5):
                out = fn()
                res = out[1] if isinstance(out, tuple) else out
                if res == dxl_sdk.COMM_SUCCESS:
                    return out
            return out

        assert retry(lambda: ph.ping(port, 2))[:2] == (1010, dxl_sdk.COMM_SUCCESS)
        for i in (1, 2):
            assert retry(lambda: ph.write1ByteTxRx(port, i, 11, 0)) == (dxl_sdk.COMM_SUCCESS, 0)
            assert retry(lambda: ph.write1ByteTxRx(port, i, 64, 1)) == (dxl_sdk.COMM_SUCCESS, 0)
        gsw = dxl_sdk.GroupSyncWrite(port, ph, 102, 2)
        gsw.addParam(1, [0x2C, 0x01])  # 300 units
        gsw.addParam(2, [0xD4, 0xFE])  # -300 units
        assert gsw.txPacket() == dxl_sdk.COMM_SUCCESS
        gsr = dxl_sdk.GroupSyncRead(port, ph, 126, 21)
        gsr.addParam(1)
        gsr.addParam(2)
        assert retry(gsr.txRxPacket) == dxl_sdk.COMM_SUCCESS
        assert gsr.getData(1, 132, 4) == 2048 + round(0.25 / RAD)
        assert gsr.getData(2, 132, 4) == 2048 + round(-0.4 / RAD)
        assert gsr.getData(1, 126, 2) == 300 and gsr.getData(2, 126, 2) == 65536 - 300
        assert servos[0].current_command() == pytest.approx(300 * AMP)
    finally:
        stop.set()
        thread.join(1.0)
        if port.is_open:
            port.closePort()
        os.close(master_fd)
        os.close(slave_fd)


def test_setup_waits_for_the_right_servo(fw):
    """Set-up fails while a servo is missing or is not an XH430-W210, and is retried."""
    servos, bus, chain, _ = setup_chain(fw)
    second = servos[1]
    second.table[0:2] = (1030).to_bytes(2, "little")  # an XM430-W210 answers as ID 2 instead
    t = run(fw, chain, bus, servos, 0, 50_000, commands=False)
    assert chain.phase == "setup_failed" and chain.joint_raw(1)["model_number"] == 1030
    assert servos[0].get("torque_enable") == 1 and servos[0].get("operating_mode") == 0
    assert second.get("operating_mode") == 3  # the wrong model was left alone
    second.table[7] = 200  # unplugged: nobody answers ID 2, the retries time out
    t = run(fw, chain, bus, servos, t, t + 250_000, commands=False)
    assert chain.phase in ("setup", "setup_failed") and chain.stats()["timeouts"] >= 1
    second.table[0:2] = (1010).to_bytes(2, "little")  # the right servo, out of the box as ID 2
    second.table[7] = 2
    t = run(fw, chain, bus, servos, t, t + 150_000, commands=False)
    assert chain.phase == "running" and second.get("operating_mode") == 0
