"""Camera frames that arrive late, with the firmware in the loop (SITL, seed 0, hover at
1 m): the vision companion's VISION_POSITION_ESTIMATE reaches the vehicle `latency`
after the exposure it describes, stamped with the exposure time on the vehicle's clock
after a TIMESYNC request (aerohook.sim.perturbations.camera_latency).

- 200 ms, stamped: each frame is fused at its exposure time; the hover stays within a
  few millimetres of the setpoint as without latency (judged on the World's truth).
  Before delayed fusion the first-order compensation (p - v age) failed missions at
  100 ms and crashed at 200 ms.
- 600 ms from 3 s on (beyond the 0.3 s horizon): every frame is refused and counted,
  none is fused as if fresh (before: 600 ms became a 176 m fly-away); the camera-loss
  failsafe holds, then lands, and the vehicle touches down softly and disarms.
- unstamped frames on the link that synchronised its clock: refused and counted.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from aerohook.sim import perturbations
from aerohook.sim.sitl import Sitl, SitlConfig
from aerohook.sim.sitl_flight import FlightPlan, fly

FEET_BELOW_COM = 0.33  # params.toml [landing_gear] feet z


@pytest.fixture(scope="module", autouse=True)
def _fwlib(make_target):
    make_target("fwlib")


class Track:
    """Per-step truth figures: tilt, the speed at the first ground contact, the drift."""

    def __init__(self, sitl: Sitl) -> None:
        self.max_tilt = 0.0
        self.touchdown = None
        self.max_xy = 0.0
        self.x0 = sitl.truth.xi[0:2].copy()

    def __call__(self, sitl: Sitl) -> None:
        tr = sitl.truth
        w, x, y, z = tr.xi[3:7]
        r22 = (w * w - x * x - y * y + z * z) / (w * w + x * x + y * y + z * z)
        self.max_tilt = max(self.max_tilt, math.degrees(math.acos(max(-1.0, min(1.0, r22)))))
        self.max_xy = max(self.max_xy, float(np.hypot(*(tr.xi[0:2] - self.x0))))
        if self.touchdown is None and sitl.t_us > 3_000_000 and bool(np.any(tr.foot_contact)):
            self.touchdown = -float(tr.nu[2])


def test_200ms_stamped_frames_are_fused_at_their_exposure_and_the_hover_holds():
    sitl = Sitl(SitlConfig(seed=0, start_on_ground=False))
    perturbations.camera_latency(sitl, 0.2)
    s = fly(sitl, 6.0, FlightPlan())
    d = sitl.diag()
    assert s["position_rms_m"] < 0.02 and s["max_tilt_deg"] < 3.0, s
    assert not s["failsafes"]
    # 30 Hz for 6 s less the 0.2 s in flight: all of them at their exposure time, none refused
    # (the frame the SITL stamps at t = 0 reads as unstamped: 0 is the "no stamp" value)
    assert d["cam_delayed"] >= 150 and d["cam_late"] == 0 and d["cam_unstamped"] <= 1
    assert np.all(d["pos_std"] < 0.02)


def test_600ms_frames_are_all_refused_counted_and_the_vehicle_lands():
    sitl = Sitl(SitlConfig(seed=0, start_on_ground=False))
    perturbations.camera_latency(sitl, 0.6, from_s=3.0)
    track = Track(sitl)
    s = fly(sitl, 14.0, FlightPlan(), each_step=track)
    d = sitl.diag()
    fused_before = 3.0 * 30.0
    # every frame exposed after 3 s (30 Hz, arriving until 13.4 s) refused, none fused
    assert d["cam_late"] >= 0.95 * (14.0 - 3.6) * 30.0
    assert d["camera_updates"] <= fused_before + 2
    reasons = [(e["reason"], e["action"]) for e in s["failsafes"]]
    assert reasons[:2] == [("camera_lost", "hold"), ("camera_lost", "land")], reasons
    assert 3.4 <= s["failsafes"][0]["t_s"] <= 3.6  # FS_CAM_HOLD_S after the last usable frame
    # a controlled landing, no fly-away: it stays near, level, touches down softly, disarms
    assert track.max_xy < 0.5 and track.max_tilt < 10.0
    assert track.touchdown is not None and track.touchdown < 1.0
    assert s["disarmed"] and sitl.truth.xi[2] == pytest.approx(FEET_BELOW_COM, abs=0.02)


def test_unstamped_frames_on_a_synchronised_link_are_refused():
    sitl = Sitl(SitlConfig(seed=0, start_on_ground=False))
    perturbations.camera_latency(sitl, 0.2, stamped=False, from_s=2.0)
    s = fly(sitl, 4.0, FlightPlan())
    d = sitl.diag()
    assert d["cam_unstamped"] >= 0.95 * 2.0 * 30.0 - 6
    assert d["camera_updates"] <= 2.0 * 30.0 + 2
    assert s["max_tilt_deg"] < 5.0
    assert s["failsafes"] and s["failsafes"][0]["reason"] == "camera_lost"
