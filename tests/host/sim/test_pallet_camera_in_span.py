"""The companion's pallet camera (LANDING_TARGET of the pallet) made inside the compiled
spans: frame for frame the bytes of the Python model (aerohook.sim.perturb.PalletCamera),
frames that decode to the pallet's pose in NED, and a mission whose spans no longer end
at each frame, with the same ground-station bytes as the hook made at the span edges."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aerohook.sim import sitl_lockstep
from aerohook.sim.perturb import PalletCamera, apply
from aerohook.sim.sitl import Sitl, SitlConfig
from aerohook.sim.sitl_mission import GroundStation, MissionPlan, fly_mission
from aerohook.sim.world import _truth
from aerohook.sim.world import ffi as wffi



def _c_frame(sitl: Sitl, tr, t_us: int, n) -> tuple[bytes, float]:
    ffi, lib = sitl.ffi, sitl.lib
    out, rng = ffi.new("uint8_t[]", 280), ffi.new("double *")
    addr = ffi.cast("void *", int(wffi.cast("uintptr_t", tr)))
    m = lib.ah_lockstep_pallet_frame(sitl._lockstep.cfg, addr, t_us, 0, [float(v) for v in n], out, rng)
    return bytes(ffi.buffer(out, m)), rng[0]


def _random_truth(g: np.random.Generator):
    tr = wffi.new("ah_world_truth_t *")
    pallet = (g.uniform(-2, 2), g.uniform(-2, 2), 0.0)
    height = g.uniform(0.05, 3.0)
    tilt = g.normal(0.0, 0.25, 2)
    yaw = g.uniform(-math.pi, math.pi)
    # a body above the pallet, tilted: q = Rz(yaw) Ry Rx (small), normalised by the model
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(tilt[1] / 2), math.sin(tilt[1] / 2)
    cr, sr = math.cos(tilt[0] / 2), math.sin(tilt[0] / 2)
    q = (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
         cr * cp * sy - sr * sp * cy)
    off = g.normal(0.0, 0.6, 2)
    xi = [pallet[0] + off[0], pallet[1] + off[1], height, *q, 0.0, 0.0]
    for i, v in enumerate(xi):
        tr.xi[i] = v
    for i, v in enumerate(pallet):
        tr.pallet_pos_W[i] = v
    tr.pallet_yaw = g.uniform(-math.pi, math.pi)
    tr.pallet_carried = int(g.uniform() < 0.1)
    return tr


def test_the_span_packs_the_python_models_bytes():
    sitl = Sitl(SitlConfig(seed=2))
    cam = PalletCamera(30.0, 0.0, seed=2)
    sitl._lockstep.attach_pallet(cam)  # the camera's constants into the span's config
    g = np.random.default_rng(7)
    seen = unseen = 0
    for i in range(400):
        tr = _random_truth(g)
        t_us = int(g.integers(0, 2**40))
        n = g.standard_normal(4)
        c_bytes, c_rng = _c_frame(sitl, tr, t_us, n)
        py = _truth(tr)
        visible, rng = (False, 0.0) if py.pallet_carried else cam.visible(py)
        if not visible:
            assert c_bytes == b""
            unseen += 1
            continue
        seen += 1
        assert c_rng == rng
        assert c_bytes == cam.frame(py, rng, t_us, sitl.pi, n), i
    assert seen > 60 and unseen > 60, (seen, unseen)


def test_a_frame_without_noise_is_the_pallets_pose_in_ned():
    sitl = Sitl(SitlConfig(seed=2))
    sitl._lockstep.attach_pallet(PalletCamera(30.0, 0.0, seed=2))
    parser = sitl.mavmod.MAVLink(None)
    g = np.random.default_rng(3)
    checked = 0
    while checked < 50:
        tr = _random_truth(g)
        tr.pallet_carried = 0
        data, rng = _c_frame(sitl, tr, 123456, np.zeros(4))
        if not data:
            continue
        m = parser.parse_buffer(data)[0]
        assert m.get_type() == "LANDING_TARGET" and m.time_usec == 123456 and m.position_valid == 1
        assert m.frame == 1 and m.type == 2  # MAV_FRAME_LOCAL_NED, LANDING_TARGET_TYPE_VISION_FIDUCIAL
        p = [tr.pallet_pos_W[i] for i in range(3)]
        assert (m.x, m.y, m.z) == pytest.approx((p[1], p[0], -p[2]), abs=1e-6)  # ENU -> NED
        assert m.distance == pytest.approx(rng, rel=1e-6)
        # the pallet's FLU frame at yaw psi in ENU is an FRD frame at heading pi/2 - psi in NED
        h = math.pi / 2 - tr.pallet_yaw
        want = np.array([math.cos(h / 2), 0.0, 0.0, math.sin(h / 2)])
        got = np.array(m.q, dtype=float)
        assert min(np.abs(got - want).max(), np.abs(got + want).max()) < 1e-6
        checked += 1


class _AtTheEdges:
    """The same camera as a plain hook: its frames made in Python at span edges."""

    def __init__(self, cam: PalletCamera) -> None:
        self.cam = cam

    def __call__(self, t, sitl, gs) -> None:
        self.cam(t, sitl, gs)

    def due_step(self, k, sitl):
        return self.cam.due_step(k, sitl)


def _mission(in_span: bool) -> tuple[dict, bytes, int, int]:
    plan, cfg = MissionPlan(max_seconds=9.0), SitlConfig(seed=5)
    cam = apply({"pallet_offset_m": 0.3, "pallet_offset_dx_m": 0.18, "pallet_offset_dy_m": 0.24}, cfg, plan, 5)
    assert isinstance(cam, PalletCamera)
    raw, holder, spans = bytearray(), [], [0]

    def on_tx(link: int, data: bytes, t_us: int) -> None:
        if link == 0:
            raw.extend(data)
        holder[0].on_tx(link, data, t_us)

    sitl = Sitl(cfg, on_tx=on_tx)
    gs = GroundStation(sitl)
    holder.append(gs)
    run = sitl._lockstep.run

    def counted(*a, **k):
        spans[0] += 1
        return run(*a, **k)

    sitl._lockstep.run = counted
    r = fly_mission(sitl, gs, plan, cam if in_span else _AtTheEdges(cam), True)
    r.pop("wall_s")
    return r, bytes(raw), cam.sent, spans[0]


def test_a_mission_with_the_camera_in_the_span_is_the_mission_with_it_at_the_edges():
    a, raw_a, sent_a, spans_a = _mission(True)
    b, raw_b, sent_b, spans_b = _mission(False)
    assert a == b and raw_a == raw_b and len(raw_a) > 1000
    assert sent_a == sent_b > 20  # the pallet was seen
    assert spans_a < spans_b / 5, (spans_a, spans_b)  # the frames no longer end the spans
