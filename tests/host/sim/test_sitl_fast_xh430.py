"""The C++ XH430 chain (firmware/hostlib/chips/sim_fast_xh430.cpp, the SITL's fast path) against
the Python simulator (aerohook.sim.devices.xh430 + dxl_packet), which is the reference:
the same instruction bytes and joint truth must give every status packet byte for byte,
every start delay, the whole control table of every servo, current_command(), torque()
and the counters. Traffic: dynamixel-sdk (an independent master), the firmware's own
XH430 chain driver, and thousands of random packets (valid, corrupted, stuffed, split,
broadcast, out of range, EEPROM writes under torque, reboot / factory reset, garbage);
then ``exchange`` in a running SITL pushes exactly what Sitl._exchange_dxl's path pushes,
and a flight is the same with either."""
from __future__ import annotations

import math
import random

import pytest

from aerohook.sim.devices import dxl_packet as dp
from aerohook.sim.devices.fast_xh430 import FastServos
from aerohook.sim.devices.xh430 import ITEMS, RAD_PER_COUNT, RAD_S_PER_UNIT, TABLE_SIZE, XH430, Rs485Bus
from aerohook.sim.devices.xh430_line import Xh430Line


@pytest.fixture(scope="module", autouse=True)
def _fwlib(make_target):
    make_target("fwlib")


def _assert_same(ref: list[XH430], fast: FastServos, what: str) -> None:
    for k, (r, f) in enumerate(zip(ref, fast.servos)):
        table = bytes(f.table)
        if bytes(r.table) != table:
            diff = [(a, r.table[a], table[a]) for a in range(TABLE_SIZE) if r.table[a] != table[a]]
            raise AssertionError(f"{what}: servo {k} tables differ (addr, python, c++): {diff[:8]}")
        assert (r.current_command(), r.torque()) == (f.current_command(), f.torque()), f"{what}: servo {k}"
        assert (r.instructions, r.crc_errors) == (f.instructions, f.crc_errors), f"{what}: servo {k} counters"


class Twin:
    """An Rs485Bus stand-in that hands every transmission to both chains; they must agree."""

    def __init__(self, ids=(1, 2), **kw) -> None:
        zc = kw.pop("zero_counts", [2048] * len(ids))
        self.ref = [XH430(i, zero_counts=z, **kw) for i, z in zip(ids, zc)]
        self.bus = Rs485Bus(self.ref)
        self.fast = FastServos(ids, zero_counts=list(zc), **kw)
        self.packets = 0
        _assert_same(self.ref, self.fast, "power-on")

    def transmit(self, data: bytes, byte_time_us: float) -> list[tuple[float, bytes]]:
        want = self.bus.transmit(data, byte_time_us)
        got = self.fast.transmit(data, byte_time_us)
        assert got == want, f"replies to {bytes(data).hex()}:\n c++ {got}\n py  {want}"
        _assert_same(self.ref, self.fast, f"after {bytes(data).hex()}")
        self.packets += 1
        return want

    def set_joint(self, k: int, theta: float, theta_dot: float, time_s: float | None = None) -> None:
        self.ref[k].set_joint(theta, theta_dot, time_s=time_s)
        self.fast.servos[k].set_joint(theta, theta_dot, time_s=time_s)
        _assert_same(self.ref, self.fast, f"set_joint({theta!r}, {theta_dot!r}, time_s={time_s!r})")

    def poke(self, k: int, addr: int, value: int) -> None:
        self.ref[k].table[addr] = value
        self.fast.servos[k].table[addr] = value


# ------------------------------------------------------------ dynamixel-sdk as the master
def test_dynamixel_sdk_traffic_gets_the_same_answers():
    import dynamixel_sdk as sdk
    from helpers.dxl_sdk_port import CapturePort

    twin = Twin((3, 4))
    port, ph = CapturePort(twin), sdk.PacketHandler(2.0)
    ph.ping(port, 3), ph.ping(port, 5), ph.broadcastPing(port)
    for addr, size in ((0, 2), (7, 1), (9, 1), (38, 2), (126, 10), (0, TABLE_SIZE), (600, 100)):
        ph.readTxRx(port, 3, addr, size)
    ph.write1ByteTxRx(port, 3, 9, 0)       # EEPROM, torque off
    ph.write1ByteTxRx(port, 3, 11, 0)      # current control
    ph.write1ByteTxRx(port, 3, 64, 1)
    ph.write1ByteTxRx(port, 3, 9, 10)      # EEPROM locked by torque: access error
    ph.write2ByteTxRx(port, 3, 102, 700)   # beyond Current Limit: limit error
    ph.write1ByteTxRx(port, 3, 102, 5)     # half an item: length error
    ph.write4ByteTxRx(port, 3, 132, 0)     # read-only
    ph.write1ByteTxRx(port, 3, 65, 2)      # out of range
    ph.write2ByteTxRx(port, 3, 102, (-100) & 0xFFFF)
    assert twin.fast.servos[0].current_command() == pytest.approx(-100 * 2.69e-3)
    twin.set_joint(0, 0.7, -1.3, 0.25)
    ph.regWriteTxRx(port, 4, 65, 1, [1])
    ph.action(port, 4)
    gsw = sdk.GroupSyncWrite(port, ph, 102, 2)
    gsw.addParam(3, [0x40, 0x00]), gsw.addParam(4, [0x10, 0x00])
    gsw.txPacket()
    gsr = sdk.GroupSyncRead(port, ph, 126, 10)
    gsr.addParam(3), gsr.addParam(4)
    assert gsr.txRxPacket() == sdk.COMM_SUCCESS
    gbr = sdk.GroupBulkRead(port, ph)
    gbr.addParam(4, 0, 2), gbr.addParam(3, 126, 4)
    gbr.txRxPacket()
    gbw = sdk.GroupBulkWrite(port, ph)
    gbw.addParam(3, 65, 1, [1]), gbw.addParam(4, 102, 2, [0x20, 0x00])
    gbw.txPacket()
    ph.write1ByteTxRx(port, 3, 68, 1), ph.read1ByteTxRx(port, 3, 68), ph.write1ByteTxRx(port, 3, 65, 0)
    twin.fast.servos[0].inject_hardware_error(0x20), twin.ref[0].inject_hardware_error(0x20)
    ph.read1ByteTxRx(port, 3, 70), ph.write1ByteTxRx(port, 3, 64, 1)
    ph.factoryReset(port, 4, 0x02), ph.reboot(port, 3), ph.factoryReset(port, 3, 0x01)
    twin.transmit(dp.packet(4, 0x10, bytes([0x01, 0x44, 0x58, 0x4C, 0x22])), 2.5)  # CLEAR
    ph.ping(port, 3)
    assert twin.packets >= 25


# ------------------------------------------------------------ the firmware's chain driver
def test_the_firmware_chain_driver_sees_the_same_servos():
    from aerohook.fw import dynamixel as fw

    twin = Twin((1, 2), zero_counts=[2048, 1000])
    master = fw.Chain((1, 2), baud=4_000_000, zero_counts=[2048, 1000], period_us=5000)
    t = 0
    theta1 = 0.0
    for step in range(4000):  # 200 ms in 50 us steps: set-up, then 200 Hz cycles
        t += 50
        if step % 20 == 0:
            s = t * 1e-6
            theta1 = -0.8 + s
            twin.set_joint(0, 0.3 * math.sin(7 * s), 2.1 * math.cos(7 * s), s)
            twin.set_joint(1, theta1, 1.0, s)
        master.set_torque(0, 0.25 * math.sin(40 * t * 1e-6), t)
        master.set_torque(1, -0.2, t)
        master.step(t)
        fw.exchange(master, twin, t)
    assert master.phase == "running" and master.stats()["cycles"] > 20 and twin.packets > 40
    assert twin.fast.servos[1].current_command() < 0.0 < abs(twin.fast.servos[0].current_command())
    # and the master read the truth back: 1 rad/s for at most one 5 ms cycle, plus a count
    assert master.joint(1)["position"] == pytest.approx(theta1, abs=0.005 + RAD_PER_COUNT)


# ------------------------------------------------------------ random traffic
_WRITABLE = [it for it in ITEMS.values() if it.writable]
_HOT = ["torque_enable", "operating_mode", "goal_current", "status_return_level", "return_delay_time", "led",
        "current_limit", "id", "homing_offset", "goal_position"]


def _value_bytes(rng: random.Random, it) -> bytes:
    v = rng.choice([it.lo, it.hi, it.lo - 1, it.hi + 1, rng.randint(it.lo, it.hi), rng.randint(it.lo, it.hi)])
    if it.name == "id":
        v = rng.choice([1, 2, 3, 4, 253])
    if it.name == "torque_enable" and rng.random() < 0.7:
        v = rng.choice([0, 1])
    if it.name == "operating_mode" and rng.random() < 0.7:
        v = 0
    if it.name == "status_return_level" and rng.random() < 0.8:
        v = 2
    if it.name == "goal_current" and rng.random() < 0.6:  # at and beyond the default Current Limit
        v = rng.choice([648, -648, 649, -649, 0, 100, -100])
    if it.name == "current_limit" and rng.random() < 0.5:
        v = rng.choice([648, 100])
    lo, hi = (-(1 << (8 * it.size - 1)), (1 << (8 * it.size - 1)) - 1) if it.signed else (0, (1 << 8 * it.size) - 1)
    v = max(lo, min(hi, v)) if rng.random() < 0.9 else rng.randint(lo, hi)
    return v.to_bytes(it.size, "little", signed=it.signed)


def _addr_data(rng: random.Random) -> tuple[int, bytes]:
    r = rng.random()
    if r < 0.55:
        it = ITEMS[rng.choice(_HOT)] if rng.random() < 0.6 else rng.choice(_WRITABLE)
        return it.addr, _value_bytes(rng, it)
    if r < 0.7:  # two adjacent items at once (torque + LED, goal current + velocity ...)
        a, b = rng.choice([("torque_enable", "led"), ("goal_pwm", "goal_current"), ("shutdown", "torque_enable")])
        ia, ib = ITEMS[a], ITEMS[b]
        gap = bytes(ib.addr - ia.addr - ia.size)
        return ia.addr, _value_bytes(rng, ia) + gap + _value_bytes(rng, ib)
    if r < 0.85:  # the indirect blocks, often with the pattern that needs stuffing
        addr = rng.choice([168, 224, 240, 578, 640, 655])
        data = bytearray(rng.randbytes(rng.randint(1, 12)))
        if rng.random() < 0.6:
            k = rng.randrange(len(data) + 1)
            data[k:k] = b"\xff\xff\xfd"
        return addr, bytes(data)
    return rng.randrange(0, 700), rng.randbytes(rng.randint(0, 6))


def _params(rng: random.Random, inst: int, ids: list[int]) -> bytes:
    le = lambda v: (v & 0xFFFF).to_bytes(2, "little")  # noqa: E731
    known = ids + [rng.randrange(253)]
    if inst == dp_inst["PING"]:
        return b"" if rng.random() < 0.9 else rng.randbytes(2)
    if inst == dp_inst["READ"]:
        addr = rng.choice([0, 7, 9, 64, 68, 70, 120, 126, 132, 224, 578, 640, rng.randrange(700)])
        n = rng.choice([1, 2, 4, 10, 27, TABLE_SIZE - addr if addr < TABLE_SIZE else 1, 0, rng.randrange(700)])
        p = le(addr) + le(n)
        return p if rng.random() < 0.92 else p[: rng.randrange(4)] + rng.randbytes(rng.randint(0, 2))
    if inst in (dp_inst["WRITE"], dp_inst["REG_WRITE"]):
        addr, data = _addr_data(rng)
        return le(addr) + data if rng.random() < 0.95 else le(addr)[: rng.randrange(3)]
    if inst == dp_inst["FACTORY_RESET"]:
        return rng.choice([b"", b"\x00", b"\x01", b"\x02", b"\xff"])
    if inst == dp_inst["CLEAR"]:
        return rng.choice([bytes([0x01, 0x44, 0x58, 0x4C, 0x22]), b"\x01\x44", rng.randbytes(5)])
    if inst == dp_inst["SYNC_READ"]:
        addr, n = rng.choice([(126, 10), (132, 4), (0, 3), (70, 1), (640, 30), (660, 4), (0, 0)])
        who = rng.sample(known + [0xFE], rng.randint(0, len(known) + 1))
        return (le(addr) + le(n) + bytes(who))[: None if rng.random() < 0.95 else rng.randrange(4)]
    if inst == dp_inst["SYNC_WRITE"]:
        if rng.random() < 0.7:
            it = ITEMS[rng.choice(["goal_current", "led", "torque_enable", "return_delay_time"])]
            addr, n = it.addr, it.size
            blocks = b"".join(bytes([i]) + _value_bytes(rng, it) for i in rng.sample(known, rng.randint(1, 3)))
        else:
            addr, n = rng.randrange(700), rng.randint(0, 4)
            blocks = rng.randbytes(rng.randint(0, 12))
        return le(addr) + le(n) + blocks
    if inst == dp_inst["BULK_READ"]:
        out = b""
        for i in rng.sample(known, rng.randint(1, len(known))):
            addr, n = rng.choice([(126, 10), (0, 2), (70, 1), (224, 8), (700, 2), (5, 0)])
            out += bytes([i]) + le(addr) + le(n)
        return out + rng.randbytes(rng.choice([0, 0, 0, 3]))
    if inst == dp_inst["BULK_WRITE"]:
        out = b""
        for i in rng.sample(known, rng.randint(1, len(known))):
            addr, data = _addr_data(rng)
            out += bytes([i]) + le(addr) + le(len(data)) + data
        return out if rng.random() < 0.85 else out[: rng.randrange(len(out) + 1)]  # the last block cut short
    return rng.randbytes(rng.randint(0, 4))


dp_inst = dict(PING=0x01, READ=0x02, WRITE=0x03, REG_WRITE=0x04, ACTION=0x05, FACTORY_RESET=0x06, REBOOT=0x08,
               CLEAR=0x10, SYNC_READ=0x82, SYNC_WRITE=0x83, BULK_READ=0x92, BULK_WRITE=0x93)
_WEIGHTS = dict(PING=5, READ=14, WRITE=30, REG_WRITE=5, ACTION=4, FACTORY_RESET=1, REBOOT=1, CLEAR=2, SYNC_READ=10,
                SYNC_WRITE=8, BULK_READ=6, BULK_WRITE=6)


def _frame(rng: random.Random, ids: list[int]) -> bytes:
    """One instruction packet, usually valid, sometimes damaged the ways a wire damages them."""
    if rng.random() < 0.03:
        inst = rng.choice([0x00, 0x07, 0x55, 0x81, 0xFF])
    else:
        inst = dp_inst[rng.choices(list(_WEIGHTS), weights=list(_WEIGHTS.values()))[0]]
    group = inst in (0x82, 0x83, 0x92, 0x93)
    dxl_id = 0xFE if group and rng.random() < 0.9 else rng.choice(ids + ids + [0xFE, rng.randrange(256)])
    pkt = bytearray(dp.packet(dxl_id, inst, _params(rng, inst, ids)))
    r = rng.random()
    if r < 0.05:                            # CRC broken
        pkt[-1 - rng.randrange(2)] ^= 1 << rng.randrange(8)
    elif r < 0.08:                          # any byte flipped
        pkt[rng.randrange(len(pkt))] ^= 1 << rng.randrange(8)
    elif r < 0.11:                          # a wrong length field, CRC made to match
        n = rng.choice([0, 1, 2, 3, len(pkt) - 6, len(pkt) - 8, 1025, 0xFFFF])
        pkt[5:7] = n.to_bytes(2, "little")
        crc = dp.crc16(bytes(pkt[:-2]))
        pkt[-2:] = bytes([crc & 0xFF, crc >> 8])
    elif r < 0.13:                          # cut short (the rest never comes)
        del pkt[rng.randrange(1, len(pkt)):]
    if rng.random() < 0.08:                 # garbage before it, partial headers included
        pkt[0:0] = rng.choice([rng.randbytes(rng.randint(1, 9)), b"\xff", b"\xff\xff", b"\xff\xff\xfd",
                               b"\xff\xff\xfd\x00\x01"])
    return bytes(pkt)


@pytest.mark.parametrize("ids, seed, packets", [((1, 2), 1, 2000), ((1, 1, 3), 2, 1000), ((2, 1, 3, 4), 3, 800)])
def test_random_instruction_packets_give_the_same_bytes(ids, seed, packets):
    rng = random.Random(seed)
    twin = Twin(ids, zero_counts=[rng.randrange(4096) for _ in ids], k_m=1.3, iota=-0.04)
    stream = b""
    sent = 0
    while sent < packets:
        stream += _frame(rng, list(ids))
        sent += 1
        if rng.random() < 0.35:             # deliver what is queued, cut into pieces at random
            bt = rng.choice([2.5, 2.5, 10.0, 1e7 / 57600, 0.0])
            while stream:
                cut = len(stream) if rng.random() < 0.6 else rng.randint(1, len(stream))
                twin.transmit(stream[:cut], bt)
                stream = stream[cut:]
        r = rng.random()
        k = rng.randrange(len(ids))
        if r < 0.3:                          # new joint truth; half-count angles test the rounding
            theta = (rng.randint(-3000, 3000) + 0.5) * RAD_PER_COUNT if rng.random() < 0.3 else rng.uniform(-4, 4)
            theta_dot = (rng.randint(-400, 400) + 0.5) * RAD_S_PER_UNIT if rng.random() < 0.3 \
                else rng.uniform(-1e9, 1e9) if rng.random() < 0.05 else rng.uniform(-8, 8)
            time_s = rng.choice([None, rng.uniform(0, 100), rng.uniform(-40, 0), rng.randint(0, 99999) / 1000.0])
            twin.set_joint(k, theta, theta_dot, time_s)
        elif r < 0.33:
            bits = rng.choice([0, 0x04, 0x20, 0x100, -1])
            twin.ref[k].inject_hardware_error(bits)
            twin.fast.servos[k].inject_hardware_error(bits)
        elif r < 0.36:                       # the raw pokes the reference's tests use
            twin.poke(k, rng.choice([68, 9, 11, 64, 102, 103, 38, 39]), rng.choice([0, 1, 2, 3, 255]))
    twin.transmit(stream, 2.5)
    assert twin.packets >= packets / 3
    # the traffic reached the rules it is meant to exercise
    assert sum(s.crc_errors for s in twin.ref) > 5 and sum(s.instructions for s in twin.ref) > packets / 3


def test_bad_input_is_refused_and_changes_nothing():
    twin = Twin((1, 2))
    twin.transmit(dp.packet(1, 3, bytes([64, 0, 1])), 2.5)  # torque on, so the current loop matters
    before = [bytes(s.table) for s in twin.fast.servos]
    for bad in ((math.nan, 0.0, None), (0.0, math.inf, None), (0.0, 0.0, math.nan), (0.0, 0.0, math.inf),
                (1e300, 0.0, None), (2.0**31 * RAD_PER_COUNT, 0.0, None)):
        with pytest.raises((ValueError, OverflowError)):  # on a spare: the reference may have written part
            XH430(1).set_joint(bad[0], bad[1], time_s=bad[2])
        with pytest.raises(ValueError):
            twin.fast.servos[0].set_joint(bad[0], bad[1], time_s=bad[2])
        with pytest.raises(ValueError):
            twin.fast.exchange([bad[0], 0.0], [bad[1], 0.0], 0.0 if bad[2] is None else bad[2])
    with pytest.raises(ValueError):
        twin.fast.transmit(bytes(8193), 2.5)
    with pytest.raises(ValueError):
        twin.fast.transmit(dp.packet(1, 1), math.nan)
    with pytest.raises(IndexError):
        twin.fast.poke(0, 660, b"\x00\x00\x00")
    assert [bytes(s.table) for s in twin.fast.servos] == before
    # the parser lost nothing either: a packet split around the refusals still arrives whole
    ping = dp.packet(2, 1)
    assert twin.transmit(ping[:5], 2.5) == []
    with pytest.raises(ValueError):
        twin.fast.transmit(bytes(9000), 2.5)
    assert len(twin.transmit(ping[5:], 2.5)) == 1
    with pytest.raises(ValueError):
        FastServos((1, 253))
    with pytest.raises(ValueError):
        FastServos((1, 2), voltage=math.nan)


# ------------------------------------------------------------ in the SITL
def _fast_exchange_in(sitl, fast: FastServos, check=None):
    """Sitl._exchange_dxl replaced by the C++ call (the servos' currents from the C++ chain too)."""
    def exchange() -> None:
        tr = sitl.truth
        th, thd, t_s = (float(tr.xi[7]), float(tr.xi[8])), (float(tr.nu[6]), float(tr.nu[7])), sitl.t_us * 1e-6
        pushed = fast.exchange(th, thd, t_s)
        if check is not None:
            check(th, thd, t_s, pushed)
    sitl._exchange_dxl = exchange
    sitl.servos = fast


def test_exchange_pushes_what_the_reference_path_pushes():
    from aerohook.sim.sitl import Sitl, SitlConfig
    from aerohook.sim.sitl_flight import FlightPlan, fly

    sitl = Sitl(SitlConfig(seed=5, fast_servos=False))  # the Python path, then the C++ call put in its place
    fast = FastServos((1, 2))
    ref = Rs485Bus([XH430(1), XH430(2)])
    for s in (*fast.servos, *ref.servos):
        s.table[8] = 6  # the firmware's 4 Mbps (a servo hears only its own rate: xh430_line)
    line = Xh430Line(ref.servos)
    lib, seen = sitl.lib, {"exchanges": 0, "bytes": 0, "current": 0}

    def check(th, thd, t_s, pushed):
        wire = fast.last_wire()
        if not wire:
            assert pushed == 0 and fast.last_replies() == []
            return
        # the reference path, Sitl._exchange_dxl's arithmetic on the Python classes
        for s, k in zip(ref.servos, range(2)):
            s.set_joint(th[k], thd[k], time_s=t_s)
        now = lib.ah_sim_time_us()
        want = [((now + int(start)) & 0xFFFFFFFF, start, data)
                for start, data in line.transmit(wire, lib.ah_app_dxl_baud())]
        got = [(at, start, data) for start, at, data in fast.last_replies()]
        assert got == want
        assert pushed == sum(len(d) for _, _, d in want)  # the UART took every byte
        _assert_same(ref.servos, fast, f"exchange at {t_s} s")
        seen["exchanges"] += 1
        seen["bytes"] += len(wire)
        seen["current"] += fast.servos[0].current_command() != 0.0

    _fast_exchange_in(sitl, fast, check)
    fly(sitl, 2.0, FlightPlan())
    d = sitl.diag()
    assert seen["exchanges"] > 300 and d["dxl_cycles"] > 300 and d["dxl_timeouts"] == 0
    assert seen["current"] > 0  # the arm was driven, not only read


def test_sitl_flight_is_the_same_with_the_cpp_servos():
    """SitlConfig.fast_servos on and off: the same flight, table for table."""
    from aerohook.sim.sitl import Sitl, SitlConfig
    from aerohook.sim.sitl_flight import FlightPlan, fly

    out = {}
    for fast in (False, True):
        sitl = Sitl(SitlConfig(seed=4, fast_servos=fast))
        assert isinstance(sitl.servos, FastServos) == fast
        s = fly(sitl, 2.5, FlightPlan())
        for k in ("wall_s", "realtime_factor"):
            s.pop(k)
        d = sitl.diag()
        out[fast] = (s, d["xi"].tolist(), d["joint_pos"].tolist(), d["joint_vel"].tolist(), d["dxl_cycles"],
                     d["dxl_timeouts"], [bytes(sv.table) for sv in sitl.servos.servos])
    assert out[True] == out[False]
    assert out[True][4] > 300 and out[True][5] == 0


def test_the_largest_transmit_and_the_supply_rounding():
    # four servos sharing ID 1 (IDs are writable): a full-table READ makes four 900-byte replies from
    # 14 input bytes, the densest output there is; the most one transmit may carry, in one call
    twin = Twin((1, 1, 1, 1), voltage=12.25, temperature=30.5)  # round-half-even: 122, 30
    assert twin.fast.servos[0].get("present_input_voltage") == 122 == twin.ref[0].get("present_input_voltage")
    for addr in (168, 578):  # both indirect blocks full of the pattern the replies must stuff
        twin.transmit(dp.packet(0xFE, 0x03, addr.to_bytes(2, "little") + b"\xff\xff\xfd" * 28), 2.5)
    read_all = dp.packet(1, 0x02, bytes([0, 0, TABLE_SIZE & 0xFF, TABLE_SIZE >> 8]))
    burst = read_all * (8192 // len(read_all))
    burst += b"\x00" * (8192 - len(burst))
    replies = twin.transmit(burst, 0.25)
    assert len(replies) == 4 * (8192 // len(read_all))
    assert max(len(d) for _, d in replies) == 7 + 2 + TABLE_SIZE + 56 + 2  # 56 stuffed FD
    for k, (v, temp) in enumerate([(11.95, -3.0), (6553.5, 300.0), (0.05, 254.5), (-1.0, 0.5)]):
        for s in (twin.ref[k],):
            s.voltage, s.temperature = v, temp
        twin.fast.servos[k].set_supply(v, temp)
        twin.set_joint(k, 0.1, 0.0)
    with pytest.raises(ValueError):
        twin.fast.servos[0].set_supply(6553.6, 20.0)  # 65536 does not fit Present Input Voltage
    with pytest.raises(ValueError):
        twin.fast.servos[0].set_supply(12.0, math.nan)
