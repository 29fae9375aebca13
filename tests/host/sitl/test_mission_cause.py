"""mission_cause names the first thing a firmware-in-the-loop mission failed at, in
the order the mission does them: catch, lift, place, tolerance, done, reported."""
from __future__ import annotations

import pytest

from aerohook.sim.sitl_scenarios import mission_cause


def record(**kw) -> dict:
    r = dict(crashed=False, texts=[], phases=[(0.0, "TAKEOFF"), (5.0, "DESCEND")], caught=True, carried=True,
             placed=True, placed_within_tol=True, place_error_m=0.123, mission_done=True,
             mission_success_reported=True)
    r.update(kw)
    return r


@pytest.mark.parametrize("flag, text", [("caught", "pallet not caught (last phase DESCEND)"),
                                        ("carried", "pallet not lifted (last phase DESCEND)"),
                                        ("placed", "pallet not placed (last phase DESCEND)"),
                                        ("placed_within_tol", "placed 12.3 cm from the target"),
                                        ("mission_done", "mission not done in time (last phase DESCEND)"),
                                        ("mission_success_reported", "firmware did not report success")])
def test_the_first_missing_step_is_named(flag, text):
    assert mission_cause(record(**{flag: False})) == text


def test_earlier_steps_win_and_aborts_come_first():
    assert mission_cause(record(carried=False, placed=False, mission_done=False)).startswith("pallet not lifted")
    assert mission_cause(record(caught=False, phases=[])) == "pallet not caught (last phase idle)"
    aborted = record(caught=False, texts=[(1.0, "Mission abort: hook lost")])
    assert mission_cause(aborted) == "Mission abort: hook lost (last phase DESCEND)"
