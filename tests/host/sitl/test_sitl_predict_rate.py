"""The estimator's time update rate with the firmware in the loop (SITL, seed 0): every
EST_PRED_DIV IMU samples and at every control step, so that the 500 Hz controller
always flies on an estimate propagated through the newest sample while each sample
is still checked at 1 kHz.
"""
from __future__ import annotations

import pytest

from aerohook.sim.sitl import Sitl, SitlConfig
from aerohook.sim.sitl_flight import FlightPlan, fly


@pytest.fixture(scope="module", autouse=True)
def _fwlib(make_target):
    make_target("fwlib")


def _run(div: int | None, steps: int = 600) -> dict:
    sitl = Sitl(SitlConfig(seed=0, params={} if div is None else {"EST_PRED_DIV": div}))
    fly(sitl, 2.5, FlightPlan())  # armed at 1 s, climbing: the controller runs
    d0 = sitl.diag()
    ctrl, stale_at_control, pending_seen = d0["control_steps"], 0, 0
    for _ in range(steps):
        sitl.step()
        d = sitl.diag()
        pending = int(sitl._diag.est_pending)
        pending_seen += pending > 0
        if d["control_steps"] != ctrl:  # the controller ran this pass: on the newest sample?
            stale_at_control += pending != 0
            ctrl = d["control_steps"]
    return {"updates": d["est_accepted"][0] - d0["est_accepted"][0], "samples": d["predicts"] - d0["predicts"],
            "rejected": d["predict_rejected"] - d0["predict_rejected"], "control": d["control_steps"] - d0["control_steps"],
            "stale": stale_at_control, "pending_seen": pending_seen}


def test_time_update_at_500_hz_in_phase_with_control_and_1_khz_on_request() -> None:
    two = _run(None)  # the default, EST_PRED_DIV = 2
    assert two["samples"] == 600 and two["rejected"] == 0  # every sample taken at 1 kHz
    assert two["control"] == 300 and two["stale"] == 0  # the controller never ran on a stale estimate
    assert two["updates"] == pytest.approx(300, abs=2)  # one time update per two samples
    assert two["pending_seen"] == pytest.approx(300, abs=2)  # half the passes end with one sample pending
    one = _run(1)
    assert one["samples"] == 600 and one["updates"] == 600 and one["pending_seen"] == 0 and one["stale"] == 0
