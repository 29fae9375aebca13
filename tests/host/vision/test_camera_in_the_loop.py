"""The thesis's ch. 6.5 experiment as a scenario, camera in the loop of the lockstep SITL: the same
flight on the firmware's estimator with the thesis's single-solution marker pose and with the
vision pipeline. With the single solution flipped poses reach the estimator (its chi-square gate
rejects many camera updates); with the pipeline none does, fewer updates are rejected and the
estimator's attitude error stays smaller."""
from __future__ import annotations

import pytest

from aerohook.vision import sim_scenario


@pytest.fixture(scope="module")
def flights(fwlib):
    return sim_scenario.camera_flips(seed=0, duration=12.0)


def test_flips_appear_with_the_single_solution(flights):
    s = flights["single"]
    # the flipped poses the estimator took can end this flight early (the failsafes then land
    # it): at least 5 s of 10 Hz camera. When it ends depends on which flipped poses get in:
    # seeds 0, 1, 2 ended after 67, 54, 65 frames with the 1 kHz time update and after 58,
    # 87, 60 with the 500 Hz one (59 for seed 0 at 1 kHz on the same code): rounding decides
    assert s["armed"] and s["frames"] >= 50
    assert s["flipped_sent"] >= 1 and s["sent_att_err_max_deg"] > 10.0
    assert s["camera_rejected"] > 0.25 * s["poses_sent"]


def test_pipeline_contains_them(flights):
    s, p = flights["single"], flights["pipeline"]
    print({k: (s[k], p[k]) for k in ("poses_sent", "flipped_sent", "camera_accepted", "camera_rejected",
                                      "est_att_err_rms_deg", "est_att_err_max_deg", "est_pos_err_max_m")})
    assert p["armed"] and not p["crashed"]
    assert p["flipped_sent"] == 0 and p["sent_att_err_max_deg"] < 5.0
    assert p["camera_rejected"] <= 0.2 * p["poses_sent"]
    assert p["camera_accepted"] >= 0.5 * p["frames"]
    assert p["est_att_err_max_deg"] < s["est_att_err_max_deg"]
    assert p["est_att_err_rms_deg"] < s["est_att_err_rms_deg"]
