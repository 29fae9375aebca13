"""The compiled lockstep stepper (firmware/hostlib/capi/lockstep_api.cpp, behind
Sitl.step / run_steps / sitl_flight.fly) against the Python Sitl step, which stays for
the configurations the compiled one does not cover and is the reference semantics: the
same configuration and seed flown both ways must give the same trajectory, firmware
state, camera frames and every byte the firmware sent, in the same steps."""
from __future__ import annotations

import numpy as np
import pytest

from aerohook.sim.sitl import Sitl, SitlConfig
from aerohook.sim.sitl_flight import FlightPlan, fly
from aerohook.sim.sitl_lockstep import SAMPLE_DTYPE


def _sitl(compiled: bool, **kw):
    tx: list = []
    s = Sitl(SitlConfig(**kw), on_tx=lambda link, data, t_us: tx.append((link, data, t_us)))
    s.force_python = not compiled
    assert s._lockstep.usable() == compiled
    return s, tx


@pytest.mark.parametrize("kw", [dict(seed=4), dict(seed=9, state_source="truth", mag_hard_iron=(1e-6, 0.0, -2e-6),
                                                   gyro_bias=(0.01, 0.0, 0.0), camera_hz=15.0)])
def test_spans_match_the_python_step(kw):
    runs = []
    for compiled in (True, False):
        s, tx = _sitl(compiled, **kw)
        s.run_steps(900)
        s.arm(True)
        s.set_setpoint([0.0, 0.0, 0.5])
        s.run_steps(700)
        d = s.diag()
        # where the seeded noise stream stands (the buffer's blocking may differ; the stream may not)
        nxt = s._z[s._zi:s._zi + 16].tolist()
        runs.append((s.truth.xi.copy(), s.truth.nu.copy(), d, tx, s.camera_frames, s.gcs.seq, s.pi.seq, nxt))
    (xa, na, da, ta, ca, ga, pa, za), (xb, nb, db, tb, cb, gb, pb, zb) = runs
    np.testing.assert_array_equal(xa, xb)
    np.testing.assert_array_equal(na, nb)
    for k in da:
        if isinstance(da[k], np.ndarray):
            np.testing.assert_array_equal(da[k], db[k], err_msg=k)
        else:
            assert da[k] == db[k], k
    assert da["armed"] and da["camera_updates"] > 10
    assert ta == tb  # every chunk: link, bytes, time stamp
    assert ca == cb and ga == gb and pa == pb
    assert len(za) == 16 and za == zb


def test_fly_in_spans_gives_the_stepwise_figures():
    out = []
    for compiled in (True, False):
        s, _ = _sitl(compiled, seed=2)
        r = fly(s, 7.0, FlightPlan(arm_move_at=5.5, arm_move_s=1.0))
        out.append({k: v for k, v in r.items() if k not in ("wall_s", "realtime_factor")})
    assert out[0] == out[1]
    assert out[0]["armed"] and out[0]["hover_samples"] > 0


def test_samples_and_errors():
    s, _ = _sitl(True, seed=1)
    samples = np.zeros(20, dtype=SAMPLE_DTYPE)
    s.run_steps(20, samples=samples)
    np.testing.assert_array_equal(samples["xi"][-1], s.truth.xi)
    assert np.all(samples["contact"] == 1)  # standing on its feet
    with pytest.raises(ValueError):
        s.run_steps(30, samples=samples)  # too few samples for the steps asked
    s.cfg.battery_v = float("nan")
    s._lockstep.cfg.battery_v = float("nan")
    with pytest.raises(ValueError, match="world step"):
        s.run_steps(5)
