"""Flight scenarios of issue 8 on the closed loop without the firmware process
(aerohook.sim.scenarios_flight): the Done-when figures they report, checked
against the issue's thresholds, and the figures checked against the recorded
response they come from."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aerohook.sim import scenarios_flight as sf
from aerohook.sim.closed_loop import ClosedLoop


def test_hover_30_s_with_the_estimator_sensor_noise_and_camera_faults():
    r = sf.hover()
    assert r["estimator"] and r["camera_faults"] and not r["error"]
    assert r["position_rms_m"] < 0.03 and r["yaw_err_max_deg"] < 2.0, r
    assert r["pass"]


def test_camera_faults_are_really_injected():
    loop = ClosedLoop(pallet_pos=None, estimator=True, seed=1, sensor_models={"cam.p_drop": 0.1, "cam.p_flip": 0.02})
    loop.hover((0.0, 0.0, 1.0))
    loop.run(10.0, lambda t, lp: ((0.0, 0.0, 1.0), 0.0, (0.0, 0.0)))
    cam = loop.estimator.stats["camera"]
    frames = 10.0 * 30.0
    assert cam["accepted"] < 0.95 * frames and cam["gated"] > 0   # dropped and flipped frames


@pytest.mark.parametrize("direction", [(1.0, 0.0), (1.0, -1.0)])
def test_one_metre_step(direction):
    r = sf.step(direction=direction)
    assert r["overshoot"] < 0.10 and r["settling_s"] < 3.0 and r["pass"], r
    assert r["settling_s"] > 0.5   # a 1 m step cannot settle instantly: the figure measures the response


def test_arm_sweep_needs_the_feed_forward():
    r = sf.arm_sweep()
    # the sweep happened: +-90 / +-60 deg at 1 rad/s
    for key in ("ff", "no_ff"):
        lo, hi = r[f"joint1_range_deg_{key}"]
        assert lo < -89.0 and hi > 89.0
        lo, hi = r[f"joint2_range_deg_{key}"]
        assert lo < -59.0 and hi > 59.0
        assert r[f"joint_rate_max_{key}"][0] == pytest.approx(1.0, abs=0.05)
    assert r["base_err_max_ff_m"] < 0.05 and r["ratio_no_ff_over_ff"] >= 2.0 and r["pass"], r


def test_wind_gust_is_felt_and_rejected():
    calm = sf.wind_gust(amp=0.0)
    gust = sf.wind_gust(amp=3.0)
    assert calm["peak_deviation_m"] < 1e-3                # no wind, no deviation
    assert gust["peak_deviation_m"] > 10 * calm["peak_deviation_m"] and gust["peak_deviation_m"] < 0.10
    assert gust["pass"] and gust["recovery_s"] < 3.0, gust


def test_every_scenario_is_registered():
    assert set(sf.SCENARIOS) == {"hover", "step", "arm_sweep", "wind_gust", "pick_and_place"}
    assert all(callable(f) for f in sf.SCENARIOS.values())
    assert math.isfinite(sf.step(seconds=4.0)["overshoot"]) and np.isfinite(sf.hover(2.0)["position_rms_m"])
