"""The scripted vehicle the mission state machine tests fly (tests/firmware/mission/):
a first-order follower of the mission's position / joint setpoints whose thrust
carries its own weight plus whatever hangs on the hook, the description it is told,
and the helpers that fly it and read the phase log."""
from __future__ import annotations

import numpy as np

from aerohook.fw.mission import Mission, MissionOutput

G = 9.80665
DT = 0.002
DESC = {"pallet": [1.2, -0.3, 0.0], "pallet_yaw": 0.4, "place": [-0.5, 0.8, 0.0], "cruise_alt": 1.1,
        "carry_alt": 1.0, "hook_drop": 0.305, "hook_in_loop": 0.12, "pallet_mass": 0.15}
HOME = np.array([0.2, 0.1, 0.33])
PICK_Z = DESC["pallet"][2] + DESC["hook_in_loop"] + DESC["hook_drop"]
PLACE_Z = DESC["place"][2] + DESC["hook_in_loop"] + DESC["hook_drop"]
HAPPY = ["takeoff", "fly_to_pallet", "descend", "lower_hook", "lift", "carry", "place", "release", "return",
         "land", "done"]


class Vehicle:
    """Follows the setpoints with a 0.1 s lag (joints 0.05 s); the ground stops it at
    home height. ``hook`` decides the hook load from the mission phase and position."""

    def __init__(self, mass: float = 1.58, hook=None, tau: float = 0.1):
        self.pos, self.vel, self.joints = HOME.copy(), np.zeros(3), np.zeros(2)
        self.mass, self.tau, self.t_us, self.load = mass, tau, 0, 0.0
        self.hook = hook or self.natural_hook
        self.stuck = False

    def natural_hook(self, v: "Vehicle", phase: str) -> float:
        """The pallet is picked when the base climbs 5 cm above the pick height in Lift,
        and set down once the base is within 3 cm of the place height."""
        if phase == "lift" and v.pos[2] > PICK_Z + 0.05:
            return DESC["pallet_mass"]
        if v.load and phase in ("place", "abort_land") and v.pos[2] < PLACE_Z + 0.03:
            return 0.0  # on the ground (pick and place grounds are both at z = 0)
        return v.load

    def step(self, m: Mission, **kw) -> MissionOutput:
        self.t_us += int(DT * 1e6)
        thrust = (self.mass + self.load) * G
        o = m.step(self.t_us, self.pos, self.vel, self.joints, thrust_z=thrust, **kw)
        if o.armed and not self.stuck:
            new = self.pos + (o.position - self.pos) * DT / self.tau
            new[2] = max(new[2], HOME[2])
            self.vel = (new - self.pos) / DT
            self.pos = new
            self.joints = self.joints + (o.joints - self.joints) * DT / 0.05
        else:
            self.vel = np.zeros(3)
        self.load = self.hook(self, o.phase)
        return o


def started(v: Vehicle, **cfg) -> Mission:
    m = Mission(**cfg)
    assert m.start(DESC, v.t_us, v.pos, joints=v.joints) == "ok"
    return m


def fly(m: Mission, v: Vehicle, seconds: float, until=None, **kw) -> list:
    log = []
    for _ in range(int(seconds / DT)):
        o = v.step(m, **kw)
        log.append((v.t_us * 1e-6, o, v.pos.copy(), v.joints.copy()))
        if until is not None and until(o):
            break
    return log


def phases(log) -> list[str]:
    out = []
    for _, o, _, _ in log:
        if not out or out[-1] != o.phase:
            out.append(o.phase)
    return out


def first(log, phase: str) -> int:
    return next(i for i, (_, o, _, _) in enumerate(log) if o.phase == phase)
