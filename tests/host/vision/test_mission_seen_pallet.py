"""The mission flies to the pallet the camera sees (LANDING_TARGET on the companion link, packed as
`vision run` packs it) and says so; without one it flies to the planned pallet and says that."""
from __future__ import annotations

import math

import numpy as np

from aerohook.vision.pipeline import pallet_fields

WORLD_PALLET = (1.3, 0.12, 0.0)   # where it really is: 32 cm from where the mission is told
YAW = 0.2


def _seen(t, sitl, gs):
    from aerohook.sim.sitl import LINK_COMPANION

    if sitl.t_us % 100_000 == 0:  # 10 Hz, as the camera would
        c, s = math.cos(YAW), math.sin(YAW)
        p, q = pallet_fields(np.array(WORLD_PALLET), np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]))
        m = sitl.pi.landing_target_encode(sitl.t_us, 0, 1, 0.0, 0.0, 1.0, 0.0, 0.0, *p, q, 2, 1)
        sitl.send(LINK_COMPANION, m.pack(sitl.pi))


def test_mission_uses_the_seen_pallet(fwlib):
    from aerohook.sim.sitl_mission import MissionPlan, run
    from aerohook.sim.sitl_mission_spans import Hook

    plan = MissionPlan(pallet=(1.0, 0.0, 0.0), pallet_yaw=YAW, world_pallet=WORLD_PALLET, max_seconds=80.0)
    seen = run(plan, on_step=Hook(_seen, period_us=100_000))  # in compiled spans, the frames at their edges
    texts = [t for _, t in seen["texts"]] if "texts" in seen else []
    print(seen.get("phases"), texts[:8])
    assert any(t.startswith("Mission pallet: camera, moved 32 cm") for t in texts)
    assert seen["caught"] and seen["success"]


def test_mission_says_when_it_uses_the_plan(fwlib):
    from aerohook.sim.sitl_mission import MissionPlan, run

    plan = MissionPlan(pallet=(1.0, 0.0, 0.0), max_seconds=60.0)
    res = run(plan)
    texts = [t for _, t in res["texts"]]
    assert "Mission pallet: plan" in texts and res["success"]
