"""What used to keep a SITL flight in the Python step now runs in compiled spans: the
marker camera model (drops and flips from the Sitl's own generator), a camera latency
(frames held back and delivered at their step), silent servos (servo_lost) and a span
that ends after a step whose USB bytes may hold a STATUSTEXT. Each is flown both ways
(``Sitl.force_python`` is the reference step) with the same seed: the same trajectory,
firmware state, camera counts and every byte the firmware sent, at the same steps."""
from __future__ import annotations

import numpy as np
import pytest

from aerohook.sim.sitl import Sitl, SitlConfig
from aerohook.sim.sitl_faults import apply_fault


def _flight(compiled: bool, fault_at: int | None = None, fault: str = "", **kw):
    tx: list = []
    s = Sitl(SitlConfig(**kw), on_tx=lambda link, data, t_us: tx.append((link, data, t_us)))
    s.force_python = not compiled
    assert s._lockstep.usable() == compiled
    s.run_steps(900)
    s.arm(True)
    s.set_setpoint([0.0, 0.0, 0.5])
    if fault_at is None:
        s.run_steps(700)
    else:
        s.run_steps(fault_at)
        apply_fault(s, fault)
        s.run_steps(700 - fault_at)
    d = s.diag()
    return s, d, tx


def _same(a, b) -> None:
    (sa, da, ta), (sb, db, tb) = a, b
    np.testing.assert_array_equal(sa.truth.xi, sb.truth.xi)
    np.testing.assert_array_equal(sa.truth.nu, sb.truth.nu)
    for k in da:
        if isinstance(da[k], np.ndarray):
            np.testing.assert_array_equal(da[k], db[k], err_msg=k)
        else:
            assert da[k] == db[k], k
    assert sa.camera_frames == sb.camera_frames
    assert sa.pi.seq == sb.pi.seq and sa.gcs.seq == sb.gcs.seq
    assert sa._z[sa._zi:sa._zi + 16].tolist() == sb._z[sb._zi:sb._zi + 16].tolist()
    assert ta == tb  # every chunk: link, bytes, time stamp


@pytest.mark.parametrize("kw", [dict(seed=6, camera_p_drop=0.3, camera_p_flip=0.2, camera_hz=50.0),
                                dict(seed=7, camera_latency_s=0.0415, camera_hz=40.0),
                                dict(seed=8, camera_latency_s=0.02, camera_p_drop=0.2, camera_p_flip=0.1)])
def test_camera_model_and_latency_in_spans_match_the_python_step(kw):
    a, b = _flight(True, **kw), _flight(False, **kw)
    _same(a, b)
    frames = a[0].camera_frames
    assert a[1]["camera_updates"] > 10  # the frames reach the estimator
    if kw.get("camera_p_drop"):
        # the model's own draws: about p of the frames, binomial bounds (5 sigma)
        n = frames["sent"] + frames["dropped"]
        p = kw["camera_p_drop"]
        assert abs(frames["dropped"] - p * n) < 5 * (n * p * (1 - p)) ** 0.5 and frames["dropped"] > 0
        assert frames["flipped"] > 0
    if kw.get("camera_latency_s"):
        assert a[1]["cam_delayed"] > 0  # fused at their exposure time, behind the present


def test_silent_servos_in_spans_match_the_python_step():
    a, b = _flight(True, 300, "servo_lost", seed=3), _flight(False, 300, "servo_lost", seed=3)
    _same(a, b)
    assert a[1]["dxl_timeouts"] > 0  # the firmware noticed


def test_a_camera_fault_in_flight_hands_held_frames_back_and_forth():
    """Frames the latency holds when the stepping changes hands (spans -> Python step ->
    spans) are delivered all the same."""
    def fly(switch: bool):
        s = Sitl(SitlConfig(seed=2, camera_latency_s=0.1))
        s.force_python = not switch
        s.run_steps(500)
        if switch:
            assert s._lockstep.st.late_n > 0
            s.force_python = True
        s.run_steps(150)
        s.force_python = not switch
        s.run_steps(350)
        return s, s.diag(), []

    _same(fly(True), fly(False))


def test_spans_stop_after_every_step_that_sent_a_statustext():
    """stop_on_text: a span ends after each step whose USB bytes hold a STATUSTEXT (pymavlink
    decodes the chunks), so a caller sees what the firmware said at the next step."""
    s = Sitl(SitlConfig(seed=1))
    chunks: list[tuple[int, bytes]] = []
    s.on_tx = lambda link, data, t_us: chunks.append((t_us, data)) if link == 0 else None
    s._lockstep.stop_on_text = True
    ends = set()
    s.arm(True)  # the firmware answers with an ACK and STATUSTEXTs (arming, the estimator, ...)
    while s.t_us < 3_000_000:
        s.run_steps(3_000_000 // s.cfg.dt_us - s._steps)
        ends.add(s.t_us)
    s._lockstep.stop_on_text = False
    parser = s.mavmod.MAVLink(None)
    parser.robust_parsing = True
    said = [t for t, data in chunks if any(m.get_type() == "STATUSTEXT" for m in parser.parse_buffer(data) or [])]
    assert len(said) >= 2
    assert {t + s.cfg.dt_us for t in said} <= ends  # a span ended right after each of them
    assert len(ends) < 3000 // 10  # and spans stayed long otherwise
