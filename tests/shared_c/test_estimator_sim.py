"""The estimator flown along kinematic truth trajectories with simulated sensors,
in C (ah_sim_run): Monte Carlo consistency, the thesis's experiment 6.5 (z-flipped
and dropped camera frames) and fault injection."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chi2

from helpers import est_reference as ref
from aerohook.estimator import Estimator
from aerohook.sim.sensors import BITS, EVENTS, SimulatedSensors, schedule

DT = 1e-3
SIG0 = np.r_[[0.02] * 3, [0.05] * 3, [0.05] * 3, [0.005] * 2, [0.02] * 2, [0.05] * 3, [0.005] * 3]
BA_SIGMA, BG_SIGMA = 0.05, 0.005   # spread of the true IMU biases = the filter's prior


@pytest.fixture(scope="module")
def flight30() -> dict:
    return ref.truth_trajectory(30.0, DT)


@pytest.fixture(scope="module")
def flight30_increments() -> dict:
    """The same flight with the IMU reporting exact per-sample increments (see
    est_reference.truth_trajectory): the consistency test measures the filter, not
    the discretization of instantaneous samples."""
    return ref.truth_trajectory(30.0, DT, imu="increment")


def fly(tr: dict, sched: np.ndarray, seed: int, rec_every: int = 100, sig0: np.ndarray = SIG0,
        sensors: dict | None = None, **config):
    """One simulated flight: true biases and the initial estimate error drawn from the
    filter's own prior (so that NEES is a fair test), sensors seeded by `seed`."""
    rng = np.random.default_rng(seed)
    ba, bg = rng.normal(0, BA_SIGMA, 3), rng.normal(0, BG_SIGMA, 3)
    sim = SimulatedSensors(DT, seed=seed + 7919)
    sim.set("imu_state.b_a", ba)
    sim.set("imu_state.b_g", bg)
    for k, v in (sensors or {}).items():
        sim.set(k, v)
    x_true = np.zeros(19)
    x_true[3:6], x_true[6:9] = tr["p"][0], tr["v"][0]
    x_true[9:11], x_true[11:13] = tr["theta"][0], tr["theta_dot"][0]
    x_true[13:16], x_true[16:19] = ba, bg
    sig = np.r_[sig0[:13], BA_SIGMA * np.ones(3), BG_SIGMA * np.ones(3)]
    d = rng.normal(size=19) * sig
    q0 = ref.wxyz(ref.rot(tr["q"][0]) * ref.rot(ref.quat_from_grp(-d[:3], 1.0, 4.0)))
    est = Estimator(q0=q0, x0=x_true + d, P0=np.diag(sig ** 2), **config)
    out = sim.run(est, tr["rows"], sched, rec_every=rec_every)
    err = out["err"]
    out["att_deg"] = np.degrees(4.0 * np.arctan(np.linalg.norm(err[:, :3], axis=1) / 4.0))  # GRP a=1, f=4 -> angle
    out["pos"] = np.linalg.norm(err[:, 3:6], axis=1)
    out["est"] = est
    return out


def test_monte_carlo_consistency(flight30_increments: dict) -> None:
    """50 runs x 30 s: IMU 1 kHz, encoders 200 Hz, camera 5 Hz, barometer 50 Hz."""
    runs = 50
    tr = flight30_increments
    sched = schedule(len(tr["t"]), DT, {"enc": 200, "cam": 5, "baro": 50})
    nees, att, pos = [], [], []
    for r in range(runs):
        out = fly(tr, sched, seed=1000 + r)
        nees.append(out["nees"])
        att.append(out["att_deg"])
        pos.append(out["pos"])
    nees = np.array(nees)
    anees = nees.mean()
    lo, hi = chi2.ppf([0.025, 0.975], runs * 19) / runs      # Bar-Shalom's ANEES band
    assert lo < anees < hi, (anees, lo, hi)
    assert np.sqrt(np.mean(np.square(att))) < 1.0
    assert np.sqrt(np.mean(np.square(pos))) < 0.05


def _flip_flight(tr: dict, gating: bool, seed: int):
    sched = schedule(len(tr["t"]), DT, {"enc": 200, "cam": 3})
    small = SIG0.copy()
    small[:3] = 0.01
    out = fly(tr, sched, seed=seed, rec_every=1, sig0=small, sensors={"cam.p_flip": 0.1, "cam.p_drop": 0.3},
              gating=gating)
    ev = out["events"]
    out["n_flipped"] = int(np.sum(ev & EVENTS["cam_flipped"] != 0))
    out["n_dropped"] = int(np.sum(ev & EVENTS["cam_dropped"] != 0))
    out["n_frames"] = int(np.sum(sched & BITS["cam"] != 0))
    # jumps: the largest change of the estimation error from one 1 ms step to the next,
    # once the start-up convergence (first 5 s) is over
    out["att_step_deg"] = float(np.abs(np.diff(out["att_deg"][5000:])).max())
    out["pos_step"] = float(np.linalg.norm(np.diff(out["err"][5000:, 3:6], axis=0), axis=1).max())
    return out


SEEDS_6_5 = (200, 201, 202, 203)


def test_experiment_6_5_gating_fixes_the_flip(flight30: dict) -> None:
    """Camera at 3 Hz, 10 % of frames z-flipped, 30 % dropped. Without the gate (the
    thesis's filter) the flipped frames are taken and the estimate jumps; with it the
    attitude error stays below 3 deg, nothing jumps and every flipped frame is gated."""
    flipped = frames = dropped = 0
    worst_off = 0.0
    for seed in SEEDS_6_5:
        on = _flip_flight(flight30, True, seed)
        assert on["att_deg"].max() < 3.0
        assert on["att_step_deg"] < 0.5 and on["pos_step"] < 0.2
        st = on["est"].stats["camera"]
        assert st["gated"] == on["n_flipped"] > 0 and st["accepted"] > 0
        flipped, frames, dropped = flipped + on["n_flipped"], frames + on["n_frames"], dropped + on["n_dropped"]

        off = _flip_flight(flight30, False, seed)   # same seed: the same frames, flips and drops
        assert off["n_flipped"] == on["n_flipped"] and off["est"].stats["camera"]["gated"] == 0
        assert off["att_step_deg"] > 1.5 and off["pos_step"] > 0.5
        worst_off = max(worst_off, float(off["att_deg"].max()))
    assert worst_off > 10.0
    # the fault really was there at the asked-for rates
    assert 0.2 < dropped / frames < 0.4 and 0.04 < flipped / (frames - dropped) < 0.16


def test_fault_injection_reports_and_reconverges() -> None:
    """NaN gyro samples, a stuck accelerometer, a camera frame 2 m off and a 5 s camera
    outage, 6 s apart: each is reported, the filter keeps running and is back to its
    nominal accuracy within 2 s of good data."""
    tr = ref.truth_trajectory(34.0, DT)
    n = len(tr["t"])
    sched = schedule(n, DT, {"enc": 200, "cam": 5, "baro": 50})
    k = lambda s: int(round(s / DT))  # noqa: E731
    nan_steps = np.r_[np.arange(k(4.0), k(4.05)), k(4.2) + np.arange(0, 700, 37)]
    sched[nan_steps] |= BITS["nan_gyro"]
    sched[k(10.0):k(12.0)] |= BITS["stuck_accel"]
    cams = np.nonzero(sched & BITS["cam"])[0]
    offset_frame = cams[np.searchsorted(cams, k(17.0))]
    sched[offset_frame] |= BITS["cam_offset"]
    sched[k(22.0):k(27.0)] &= np.uint8(~BITS["cam"] & 0xFF)
    out = fly(tr, sched, seed=77, rec_every=1, sensors={"cam_offset": [2.0, 0.0, 0.0]})
    ev, est = out["events"], out["est"]
    att, pos = out["att_deg"], out["pos"]
    rec = lambda s: k(s) - 1  # noqa: E731  (record i is step i+1)

    # reported: every NaN sample, the stuck accelerometer, the 2 m frame, the outage
    assert est.stats["imu"]["invalid"] == len(nan_steps)
    assert np.all(ev[nan_steps + 1] & EVENTS["imu_rejected"])
    stuck = np.nonzero(ev & EVENTS["accel_stuck"])[0]
    assert stuck.min() < k(10.1) and k(11.9) < stuck.max() <= k(12.0) + 1
    assert ev[offset_frame] & EVENTS["cam_gated"]
    assert np.sum(ev & EVENTS["cam_gated"] != 0) == 1
    timeout = np.nonzero(ev & EVENTS["cam_timeout"])[0]
    assert timeout.min() < k(24.0) and timeout.max() < k(27.1)
    assert est.faults >= {"imu_input", "accel_stuck", "gated", "camera_timeout"}

    # it kept running (every good sample was used) and stayed finite
    assert est.stats["imu"]["accepted"] == n - 1 - len(nan_steps)
    assert np.all(np.isfinite(out["err"]))
    # back to nominal accuracy 2 s after each fault ends (and until the next one)
    for end, nxt in ((4.9, 10.0), (12.0, 17.0), (17.2, 22.0), (27.0, 34.0)):
        seg = slice(rec(end + 2.0), rec(nxt))
        assert att[seg].max() < 1.0, (end, att[seg].max())
        assert pos[seg].max() < 0.05, (end, pos[seg].max())


def test_camera_latency_compensation_helps(flight30: dict) -> None:
    """Frames 100 ms old: predicting the measurement at the capture time beats
    treating the frame as current (same seed, same frames)."""
    tr = ref.truth_trajectory(10.0, DT)
    sched = schedule(len(tr["t"]), DT, {"enc": 200, "cam": 5})
    rms = {}
    for comp in (1, 0):
        out = fly(tr, sched, seed=31, rec_every=10, sensors={"cam_latency_steps": 100}, cam_latency_comp=comp,
                  gating=False)
        rms[comp] = float(np.sqrt(np.mean(out["pos"][200:] ** 2)))
    assert rms[1] < 0.7 * rms[0], rms
    assert rms[1] < 0.05


def test_gate_lockout_is_broken_by_relock() -> None:
    """A filter that is confidently wrong (3 m off, tiny P) gates every frame; after
    cam_relock_frames of them, or sooner once three that agree span 0.35 s without a
    fused frame, it re-opens P, takes the camera and converges."""
    tr = ref.truth_trajectory(12.0, DT)
    sched = schedule(len(tr["t"]), DT, {"enc": 200, "cam": 5})
    sim = SimulatedSensors(DT, seed=2)
    x0 = np.zeros(19)
    x0[3:6] = tr["p"][0] + np.array([3.0, 0.0, 0.0])
    x0[6:9], x0[9:11], x0[11:13] = tr["v"][0], tr["theta"][0], tr["theta_dot"][0]
    sig = SIG0.copy()
    sig[3:6] = 0.01
    est = Estimator(q0=tr["q"][0], x0=x0, P0=np.diag(sig ** 2))
    out = sim.run(est, tr["rows"], sched, rec_every=10)
    assert "camera_relock" in est.faults and est.stats["camera"]["gated"] >= 3   # the agreeing run
    pos = np.linalg.norm(out["err"][:, 3:6], axis=1)
    assert pos[0] > 2.5 and pos[-300:].max() < 0.05
