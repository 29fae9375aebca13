"""A perturbed firmware-in-the-loop mission and one aborted in a phase fly in compiled
spans (the perturbations' hooks and the abort at span edges) and give what the Python
step gives, every step in Python (``sitl_mission.run(spans=False)``), with the same seed:
the same result, exactly, and the same bytes on the ground station's link."""
from __future__ import annotations

from aerohook.sim.perturb import Perturbations, apply, draw_perturbations
from aerohook.sim.sitl import Sitl, SitlConfig
from aerohook.sim.sitl_mission import GroundStation, MissionPlan, fly_mission

SEED = 19


def _mission(spans: bool, plan: MissionPlan, perturb: Perturbations | None = None) -> tuple[dict, bytes, object]:
    cfg = SitlConfig(seed=SEED)
    hook = None
    if perturb is not None:
        hook = apply(draw_perturbations(perturb, SEED, 0), cfg, plan, SEED)
    raw = bytearray()
    holder: list[GroundStation] = []

    def on_tx(link: int, data: bytes, t_us: int) -> None:
        if link == 0:
            raw.extend(data)
        holder[0].on_tx(link, data, t_us)

    sitl = Sitl(cfg, on_tx=on_tx)
    sitl.force_python = not spans
    gs = GroundStation(sitl)
    holder.append(gs)
    r = fly_mission(sitl, gs, plan, hook, spans)
    r.pop("wall_s")
    return r, bytes(raw), hook


def test_a_perturbed_mission_in_spans_is_the_python_steps_mission():
    """Gusts and turbulence, a gyro-bias step, 100 ms camera latency at 20 Hz with 10 %
    flips and the pallet 0.3 m off with the companion's pallet camera, into the approach."""
    p = Perturbations(wind=(3.0, 1.0, 3.0), gyro_bias_step=(0.03, 4.0), camera_latency=0.1, camera_hz=20.0,
                      camera_flips=0.10, pallet_offset=0.3).validate()
    plan = dict(max_seconds=8.0)
    a, raw_a, hook_a = _mission(True, MissionPlan(**plan), p)
    b, raw_b, hook_b = _mission(False, MissionPlan(**plan), p)
    assert a == b
    assert raw_a == raw_b and len(raw_a) > 10_000
    bias_a, cam_a = hook_a.hooks
    assert bias_a.done and bias_a.done == hook_b.hooks[0].done  # the bias step happened
    assert cam_a.sent > 0 and cam_a.sent == hook_b.hooks[1].sent  # the pallet camera saw the pallet
    assert [ph for _, ph in a["phases"]][:2] == ["takeoff", "fly_to_pallet"]


def test_an_abort_in_a_phase_in_spans_is_the_python_steps_abort():
    plan = dict(abort_in="fly_to_pallet", abort_after_s=1.25, max_seconds=7.0)
    a, raw_a, _ = _mission(True, MissionPlan(**plan))
    b, raw_b, _ = _mission(False, MissionPlan(**plan))
    assert a == b and raw_a == raw_b
    assert a["abort_sent_at_s"] is not None
    start = next(t for t, ph in a["phases"] if ph == "fly_to_pallet")
    # the loop's rule: the first step 1.25 s after the step that saw the phase (1 ms steps)
    assert 1.25 <= a["abort_sent_at_s"] - start <= 1.25 + 0.0025
    assert any(ph.startswith("abort") for _, ph in a["phases"])


def test_the_ground_stations_frames_alone_give_the_same_mission():
    """With keep_frames (what sitl_mission.run sets) the spans hand back only the three
    kinds of frames the ground station decodes: the same mission, a fraction of the calls."""
    plan = dict(max_seconds=8.0)
    full, _, _ = _mission(True, MissionPlan(**plan))
    calls: list[int] = []
    holder: list[GroundStation] = []

    def on_tx(link: int, data: bytes, t_us: int) -> None:
        calls.append(len(data))
        holder[0].on_tx(link, data, t_us)

    sitl = Sitl(SitlConfig(seed=SEED), on_tx=on_tx)
    gs = GroundStation(sitl)
    holder.append(gs)
    sitl._lockstep.keep_frames(gs.frame_ids)
    kept = fly_mission(sitl, gs, MissionPlan(**plan))
    kept.pop("wall_s")
    assert kept == full
    assert 0 < len(calls) < 8.0 * 1000 / 20  # the telemetry came on most steps; these on a few
    assert not sitl._lockstep.st.tx_unfiltered
