"""summary.json's ``pass``: at least 95 % of the runs succeeded and none of them
crashed. 19 successes of 20 is 95 %; the twentieth run decides by what it was: a
mission that gave up and landed passes, a crash (tilt over 45 deg, touchdown over
1 m/s, a foot on the pallet) fails, whatever the rate."""
from __future__ import annotations

import math

import pytest

from aerohook.campaign.records import summarize
from aerohook.campaign.runner import WALL_COLUMN

SPEC = {"scenario": "pick_and_place", "sitl": True, "seed": 19, "vary": {}}


def _rows(n: int, failures: dict[int, str]) -> dict[int, dict]:
    rows = {}
    for k in range(n):
        bad = failures.get(k)
        rows[k] = {"run": k, "seed": 1000 + k, "success": bad is None, "reason": bad or "",
                   "place_error_m": math.nan if bad else 0.01, "mission_s": 50.0, WALL_COLUMN: 1.0}
    return rows


@pytest.mark.parametrize("failures, crashes, passes", [
    ({}, 0, True),
    ({7: "Mission abort: not_caught (last phase done)"}, 0, True),
    ({7: "crashed: a foot struck the pallet (1x) (tilt 12 deg, touchdown 0.40 m/s)"}, 1, False),
    ({7: "crashed (tilt 80 deg, touchdown 2.10 m/s)"}, 1, False),
    ({3: "Mission abort: timeout (last phase done)", 7: "Mission abort: not_caught (last phase done)"}, 0, False),
])
def test_pass_needs_95_percent_and_no_crash(failures, crashes, passes):
    s = summarize(SPEC, _rows(20, failures), wall_s=10.0, engine="local pool of 1", workers=1, runs_now=20)
    assert s["successes"] == 20 - len(failures)
    assert s["crashes"] == crashes
    assert s["pass"] is passes


def test_a_single_crashed_run_fails_even_a_large_campaign():
    s = summarize(SPEC, _rows(200, {150: "crashed (tilt 50 deg, touchdown 0.30 m/s)"}), wall_s=10.0,
                  engine="local pool of 1", workers=1, runs_now=200)
    assert s["success_rate"] == pytest.approx(199 / 200) and s["crashes"] == 1
    assert s["pass"] is False
