"""The fast paths the lockstep SITL takes (see `aerohook bench sitl`) give what the plain
definitions give: the table-driven Dynamixel CRC against dynamixel-sdk, the buffered
noise stream against numpy drawing one sample at a time, the shared framing of the
C++ servo chain's framing of a split stream against whole packets, the finite checks of the chip
truth, the plain-float camera pose against scipy, the packed world input against bad
input."""
from __future__ import annotations

import random
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook.sim.plant import PlantConfig
from aerohook.servo import dxl_packet
from aerohook.sim.devices.i2c_bus import finite_scalar, finite_vector
from aerohook.sim.world import World

dxl_sdk = pytest.importorskip("dynamixel_sdk")


def test_table_crc_equals_dynamixel_sdk():
    ph = dxl_sdk.PacketHandler(2.0)
    rng = random.Random(7)
    assert dxl_packet.crc16(b"123456789") == 0xFEE8  # CRC-16/UMTS check value
    for _ in range(300):
        data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 120)))
        assert dxl_packet.crc16(data) == ph.updateCRC(0, list(data), len(data))


def test_buffered_noise_is_numpys_stream_one_draw_at_a_time():
    from aerohook.sim.sitl import Sitl

    fake = SimpleNamespace(rng=np.random.default_rng(11), _z=[], _zi=0, _NOISE_BLOCK=7)  # tiny block: many refills
    ref = np.random.default_rng(11)
    for k in range(200):
        sigma = (0.03, 0.002, 0.5)[k % 3]
        got = Sitl._gauss3(fake, sigma)
        want = ref.normal(0.0, sigma, 3)
        assert np.array_equal(np.array(got), want)


def _random_traffic(rng: random.Random) -> tuple[list[bytes], list[bytes]]:
    """Instruction packets (some corrupted) with garbage between; and the same stream split
    across writes at random places."""
    ph = []
    for _ in range(60):
        kind = rng.randrange(5)
        if kind == 0:
            p = dxl_packet.packet(0xFE, 0x82, bytes([132, 0, 8, 0, 1, 2]))  # SYNC_READ position+velocity
        elif kind == 1:
            cur = rng.randrange(-300, 300) & 0xFFFF
            p = dxl_packet.packet(0xFE, 0x83, bytes([102, 0, 2, 0, 1, cur & 0xFF, cur >> 8, 2, cur & 0xFF, cur >> 8]))
        elif kind == 2:
            p = dxl_packet.packet(rng.choice((1, 2)), 0x02, bytes([rng.randrange(0, 140), 0, 4, 0]))
        elif kind == 3:
            p = dxl_packet.packet(rng.choice((1, 2, 0xFE)), 0x03, bytes([65, 0, rng.randrange(2)]))
        else:
            p = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 12)))
        if rng.random() < 0.1 and len(p) > 8:
            p = p[:-1] + bytes([p[-1] ^ 0x55])  # bad CRC
        ph.append(p)
    stream = b"".join(ph)
    cuts = sorted(rng.sample(range(1, len(stream)), 40))
    return ph, [stream[a:b] for a, b in zip([0] + cuts, cuts + [len(stream)])]


def test_split_traffic_is_framed_as_whole_packets(make_target):
    """The C++ servo chain's framing: the stream split at random places gives the replies
    (one transmit's replies come in the servos' send order, so compared as a set), tables and
    CRC-error counts it gives packet by packet."""
    make_target("fwlib")
    from aerohook.sim.devices.fast_xh430 import FastServos
    packets, chunks = _random_traffic(random.Random(3))
    runs = []
    for pieces in (chunks, packets):
        chain = FastServos((1, 2))  # power-on afresh
        for s in chain.servos:
            s.set_joint(0.3, -0.2, time_s=1.0)
        replies = [d for piece in pieces for _, d in chain.transmit(piece, 2.5)]
        runs.append((sorted(replies), [bytes(s.table) for s in chain.servos], [s.crc_errors for s in chain.servos]))
    assert runs[0] == runs[1]
    assert len(runs[0][0]) > 20 and runs[0][2][0] > 0  # replies, and the corrupted packets were counted
    for d in runs[0][0]:
        assert dxl_packet.crc16(d[:-2]) == d[-2] | d[-1] << 8  # every status packet intact


def test_bad_truth_is_refused_by_the_finite_checks():
    for bad in ((0.0, float("nan"), 1.0), (1.0, 2.0), np.zeros((3, 1)), "abc"):
        with pytest.raises(ValueError):
            finite_vector(bad, "x")
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError):
            finite_scalar(bad, "x")
    assert finite_vector(np.array([1, 2, 3]), "x") == (1.0, 2.0, 3.0)


def test_camera_pose_in_plain_floats_equals_scipy():
    from aerohook.sim.sitl import _camera_pose_ned, _enu_to_ned_pose, _quat_mul, _rotvec_to_quat

    rng = np.random.default_rng(2)
    for k in range(300):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        p = rng.normal(size=3)
        v = rng.normal(0.0, 1e-4 if k % 3 == 0 else 0.5, 3)
        r = Rotation.from_quat([q[1], q[2], q[3], q[0]]) * Rotation.from_rotvec(v)
        xyzw = r.as_quat()
        want_q = np.array([xyzw[3], *xyzw[:3]])
        got_q = np.array(_quat_mul(q.tolist(), _rotvec_to_quat(v.tolist())))
        assert min(np.abs(got_q - want_q).max(), np.abs(got_q + want_q).max()) < 1e-12
        p_ned, rpy = _enu_to_ned_pose(p, want_q)
        got_p, got_rpy = _camera_pose_ned(p.tolist(), got_q.tolist())
        if abs(rpy[1]) > 1.5:
            continue  # near gimbal lock the Euler split is ill-conditioned
        assert np.allclose(got_p, p_ned, atol=1e-15)
        assert np.allclose(np.angle(np.exp(1j * (np.array(got_rpy) - rpy))), 0.0, atol=1e-9)


def test_packed_world_input_rejects_bad_input_and_leaves_the_world_alone():
    w = World(config=PlantConfig(joint_input="current"))
    w.place_on_ground()
    xi0 = w.xi
    for throttle in ([0.0, 0.0, float("nan"), 0.0], [0.0] * 3, np.zeros((4, 1)), [0.0, 0.0, -1.0, 0.0], "abcd"):
        with pytest.raises(ValueError):
            w.step(1e-3, throttle)
    with pytest.raises(ValueError):
        w.step(1e-3, [0.0] * 4, joint_cmd=(0.0, float("inf")))
    assert np.array_equal(w.xi, xi0) and w.t == 0.0
    tr = w.step(1e-3, np.full(4, 10.0), [0.1, -0.1], battery_v=16.0)
    assert w._in.throttle[2] == 10.0 and list(w._in.joint_cmd) == [0.1, -0.1] and w._in.battery_v == 16.0
    assert list(w._in.f_hook_W) == [0.0, 0.0, 0.0]
    # the truth's arrays are made on first use from one copy of the C struct
    assert tr.foot_force_W.shape == (4, 3) and np.array_equal(tr.xi, w.xi) and tr.t == pytest.approx(1e-3)
    assert np.allclose(tr.contact_force_W, tr.foot_force_W.sum(axis=0) + tr.hook_force_W + tr.pallet_force_W)
    with pytest.raises(AttributeError):
        tr.no_such_field  # noqa: B018
