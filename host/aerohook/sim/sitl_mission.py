"""Pick-and-place with the whole firmware in the loop: the World with the pallet
placed, the lockstep ``Sitl`` (sensors, estimator, controller, actuators, MAVLink
node) and the firmware's own mission (firmware/src/mission/, run by the flight app),
commanded only over the firmware's USB MAVLink link as a ground station would:

- ``upload_at``: AH_PICK_PLACE_MISSION (pallet pose, place point, altitudes; ENU);
- ``arm_at``: COMPONENT_ARM_DISARM (the firmware's pre-arm checks);
- ``start_at``: MAV_CMD_AH_MISSION_START (refused when disarmed / not converged);
- optionally MAV_CMD_AH_MISSION_ABORT ``abort_after_s`` into the phase ``abort_in``;

then the run goes on until the firmware reports the mission done (or ``max_seconds``).
The phase timeline is what the firmware sent (STATUSTEXT "Mission: PHASE", decoded by
pymavlink with the project dialect); caught / carried / placed / crashed come from the
World's truth, not from the firmware. A foot touching the resting pallet's body (it is
an obstacle, ah_world.h) is a crash-level failure ("pallet_strikes": touches begun,
"landed_on_pallet": a foot still on it at the end); the hook touching the body is
counted ("pallet_hook_touches") but is no crash.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .sitl import LINK_USB, Sitl, SitlConfig
from .sitl_downlink import FrameFilter
from .world import PALLET_CONTACT_HOOK

__all__ = ["MissionPlan", "GroundStation", "fly_mission", "run", "monte_carlo", "MAV_CMD_AH_MISSION_START",
           "MAV_CMD_AH_MISSION_ABORT", "PHASE_PREFIX"]

MAV_CMD_AH_MISSION_START = 44901  # aerohook.xml
MAV_CMD_AH_MISSION_ABORT = 44902
MAV_CMD_COMPONENT_ARM_DISARM = 400
PHASE_PREFIX = "Mission: "


def _firmware_default(name: str) -> Any:
    """A field of the firmware's default mission description (mission_description.h,
    defaults in mission.h), so the plan never keeps a second copy of them."""
    from ..fw.mission import default_description

    v = default_description()[name]
    return tuple(v) if isinstance(v, list) else v


@dataclass
class MissionPlan:
    # what AH_PICK_PLACE_MISSION uploads (the description fields it carries, by name)
    pallet: tuple[float, float, float] = field(default_factory=lambda: _firmware_default("pallet"))  # ENU [m]
    pallet_yaw: float = field(default_factory=lambda: _firmware_default("pallet_yaw"))
    place: tuple[float, float, float] = field(default_factory=lambda: _firmware_default("place"))
    cruise_alt: float = field(default_factory=lambda: _firmware_default("cruise_alt"))
    carry_alt: float = field(default_factory=lambda: _firmware_default("carry_alt"))
    pallet_mass: float = 0.0        # 0: the firmware's default
    speed_xy: float = 0.0           # 0: the firmware's default
    upload_at: float = 0.5
    arm_at: float = 1.0
    start_at: float = 1.5
    abort_in: str | None = None     # phase name, e.g. "carry"
    abort_after_s: float = 0.0      # into that phase
    max_seconds: float = 120.0
    linger_s: float = 1.0           # keep simulating after "done" (the vehicle must stay put)
    place_tol: float = 0.10
    world_pallet: tuple[float, float, float] | None = None  # where it really is (None: where the mission says)


@dataclass
class GroundStation:
    """The firmware's USB link as seen from the ground: what it sent, decoded (pymavlink)."""
    sitl: Sitl
    texts: list[tuple[float, str]] = field(default_factory=list)       # (t [s], STATUSTEXT)
    acks: list[tuple[float, int, int]] = field(default_factory=list)   # (t, command, result)
    phases: list[tuple[float, str]] = field(default_factory=list)      # (t, phase name)
    # AH_MISSION_STATUS: (t, phase, abort_cause, flags, load_mass)
    status: list[tuple[float, int, int, int, float]] = field(default_factory=list)

    def __post_init__(self) -> None:
        mav = self.sitl.mavmod
        self.parser = mav.MAVLink(None)
        self.parser.robust_parsing = True
        # only the frames read below reach pymavlink (the rest of the telemetry is skipped by header)
        self.frame_ids = {mav.MAVLINK_MSG_ID_STATUSTEXT, mav.MAVLINK_MSG_ID_AH_MISSION_STATUS,
                          mav.MAVLINK_MSG_ID_COMMAND_ACK}
        self._frames = FrameFilter(self.frame_ids)

    def on_tx(self, link: int, data: bytes, t_us: int) -> None:
        if link != LINK_USB:
            return
        t = t_us * 1e-6
        data = self._frames.feed(data)
        if not data:
            return
        for m in self.parser.parse_buffer(data) or []:
            kind = m.get_type()
            if kind == "STATUSTEXT":
                text = m.text
                self.texts.append((t, text))
                if text.startswith(PHASE_PREFIX):
                    self.phases.append((t, text[len(PHASE_PREFIX):]))
            elif kind == "AH_MISSION_STATUS":
                self.status.append((t, int(m.phase), int(m.abort_cause), int(m.flags), float(m.load_mass)))
            elif kind == "COMMAND_ACK":
                self.acks.append((t, int(m.command), int(m.result)))

    # ---- uplink (packed by the GCS's pymavlink sender, fed into the firmware's link)
    def command(self, cmd: int, *params: float) -> None:
        p = list(params) + [0.0] * (7 - len(params))
        s = self.sitl
        s.send(LINK_USB, s.gcs.command_long_encode(1, 1, cmd, 0, *p).pack(s.gcs))

    def upload(self, plan: MissionPlan) -> None:
        s = self.sitl
        # the message's own field list (the dialect) names the plan's fields to send
        msg = s.mavmod.MAVLink_ah_pick_place_mission_message
        names = [f for f in msg.fieldnames if not f.startswith("target_")]
        values = [np.asarray(getattr(plan, f), dtype=np.float64).tolist() for f in names]
        m = s.gcs.ah_pick_place_mission_encode(1, 1, *values)
        s.send(LINK_USB, m.pack(s.gcs))

    def last_ack(self, cmd: int) -> int | None:
        for _, c, r in reversed(self.acks):
            if c == cmd:
                return r
        return None

    @property
    def phase(self) -> str:
        return self.phases[-1][1] if self.phases else "idle"


def _tilt(q) -> float:
    w, x, y, z = (float(v) for v in q)
    r22 = (w * w - x * x - y * y + z * z) / (w * w + x * x + y * y + z * z)
    return math.acos(max(-1.0, min(1.0, r22)))


def fly_mission(sitl: Sitl, gs: GroundStation, plan: MissionPlan,
                on_step: Callable[[float, Sitl, GroundStation], None] | None = None,
                spans: bool = True) -> dict[str, Any]:
    """Fly the plan on an existing Sitl whose on_tx is ``gs.on_tx``; returns the figures.
    ``on_step(t, sitl, gs)`` runs before every step (fault injection), or only at the steps
    its ``due_step(k, sitl)`` names (then the mission flies in compiled spans). ``spans``
    False: one step at a time (the reference the spans are tested against)."""
    dt = sitl.cfg.dt_us * 1e-6
    n_max = int(round(plan.max_seconds / dt))
    sitl.world.set_pallet(list(plan.world_pallet or plan.pallet), plan.pallet_yaw)
    vehicle_start = sitl.truth.xi[0:3].copy()
    events = sorted([(plan.upload_at, "upload"), (plan.arm_at, "arm"), (plan.start_at, "start")])
    max_tilt, max_touch, carried_z = 0.0, 0.0, -math.inf
    pallet_strikes, hook_touches, pallet_was = 0, 0, 0   # touches of the resting pallet's body (rising edges)
    abort_sent_at = None
    vehicle_at_abort = None
    pallet_carried_at_abort = False
    done_at = None
    phase_t0 = 0.0
    last_phase = "idle"
    wall0 = time.perf_counter()
    k = 0
    # compiled spans unless Python must act on every step (a hook without due_step)
    spans = spans and (on_step is None or hasattr(on_step, "due_step")) and sitl._lockstep.usable()

    def act(what: str) -> None:
        if what == "upload":
            gs.upload(plan)
        elif what == "arm":
            gs.command(MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
        else:
            gs.command(MAV_CMD_AH_MISSION_START)

    if spans:
        from .sitl_mission_spans import fly_spans
        f = fly_spans(sitl, gs, events, n_max, plan.linger_s, act, _tilt,
                      lambda: gs.command(MAV_CMD_AH_MISSION_ABORT), plan.abort_in, plan.abort_after_s, on_step)
        max_tilt, max_touch, carried_z = f["max_tilt"], f["max_touch"], f["carried_z"]
        pallet_strikes, hook_touches, done_at, k = f["pallet_strikes"], f["hook_touches"], f["done_at"], f["k"]
        abort_sent_at, pallet_carried_at_abort = f["abort_sent_at"], f["pallet_carried_at_abort"]
        vehicle_at_abort = f["vehicle_at_abort"]
    for k in ([] if spans else range(n_max)):  # the step-by-step loop
        t = k * dt
        while events and events[0][0] <= t:
            act(events.pop(0)[1])
        if gs.phase != last_phase:
            last_phase, phase_t0 = gs.phase, t
        if (plan.abort_in is not None and abort_sent_at is None and last_phase == plan.abort_in
                and t - phase_t0 >= plan.abort_after_s):
            gs.command(MAV_CMD_AH_MISSION_ABORT)
            abort_sent_at = t
            pallet_carried_at_abort = bool(sitl.truth.pallet_carried)
            vehicle_at_abort = sitl.truth.xi[0:3].copy()
        if on_step is not None:
            on_step(t, sitl, gs)
        tr = sitl.step()
        pc = tr.pallet_contact  # every step: a strike may last only a few ms
        if pc != pallet_was:
            pallet_strikes += bool(pc & 15 and not pallet_was & 15)
            hook_touches += bool(pc & PALLET_CONTACT_HOOK and not pallet_was & PALLET_CONTACT_HOOK)
            pallet_was = pc
        if k % 10 == 9:  # figures at 100 Hz
            max_tilt = max(max_tilt, _tilt(tr.xi[3:7]))
            if np.any(tr.foot_contact) or tr.hook_contact:
                max_touch = max(max_touch, -float(tr.nu[2]))
            if tr.pallet_carried:
                carried_z = max(carried_z, float(tr.pallet_pos_W[2]))
        if done_at is None and gs.phase == "done":
            done_at = t
        if done_at is not None and t - done_at >= plan.linger_s:
            break
    wall = time.perf_counter() - wall0
    w, tr = sitl.world, sitl.truth
    d = sitl.diag()
    pal = np.array(tr.pallet_pos_W, dtype=np.float64)
    caught = w.n_catches > 0
    carried = caught and carried_z > w.ground_z + 0.1
    on_ground = (not tr.pallet_carried) and abs(pal[2] - w.ground_z) < 1e-3
    placed = on_ground and w.n_releases > 0
    err_xy = float(np.hypot(pal[0] - plan.place[0], pal[1] - plan.place[1]))
    crashed = max_tilt > math.radians(45.0) or max_touch > 1.0 or pallet_strikes > 0
    texts = [s for _, s in gs.texts]
    success_reported = "Mission result: success" in texts
    return {
        "seed": sitl.cfg.seed,
        "duration_s": (k + 1) * dt,
        "wall_s": wall,
        "pallet_start_m": list(map(float, plan.pallet)),
        "place_target_m": list(map(float, plan.place)),
        "caught": bool(caught),
        "carried": bool(carried),
        "placed": bool(placed),
        "place_error_m": err_xy,
        "placed_within_tol": bool(placed and err_xy <= plan.place_tol),
        "crashed": bool(crashed),
        "pallet_strikes": pallet_strikes,
        "pallet_hook_touches": hook_touches,
        "landed_on_pallet": bool(tr.pallet_contact & 15),
        "max_tilt_deg": math.degrees(max_tilt),
        "max_touchdown_speed_m_s": max_touch,
        "pallet_final_m": pal.tolist(),
        "vehicle_final_m": tr.xi[0:3].tolist(),
        "armed_at_end": bool(d["armed"]),
        "mission_done": done_at is not None,
        "mission_success_reported": success_reported,
        "phases": [(round(t, 3), p) for t, p in gs.phases],
        "texts": [(round(t, 3), s) for t, s in gs.texts],
        "acks": gs.acks,
        "status": gs.status,
        "pallet_mass_kg": float(w.pallet_mass),
        "abort_sent_at_s": abort_sent_at,
        "pallet_carried_at_abort": pallet_carried_at_abort,
        "vehicle_at_abort_m": None if vehicle_at_abort is None else vehicle_at_abort.tolist(),
        "vehicle_start_m": vehicle_start.tolist(),
        "mode_at_end": int(d["mode"]),
        "failsafe_at_end": int(d["failsafe"]),
        "success": bool(placed and err_xy <= plan.place_tol and not crashed and success_reported),
    }


def run(plan: MissionPlan | None = None, config: SitlConfig | None = None,
        on_step: Callable[[float, Sitl, GroundStation], None] | None = None, spans: bool = True) -> dict[str, Any]:
    """A fresh Sitl (one firmware instance) flying ``plan`` (``spans`` False: every step in Python)."""
    plan = plan or MissionPlan()
    holder: list[GroundStation] = []
    sitl = Sitl(config, on_tx=lambda link, data, t_us: holder[0].on_tx(link, data, t_us))
    gs = GroundStation(sitl)
    holder.append(gs)
    sitl._lockstep.keep_frames(gs.frame_ids)  # the ground station is all that reads the links
    sitl.force_python = not spans
    return fly_mission(sitl, gs, plan, on_step, spans)


def monte_carlo(runs: int = 20, seed: int = 0, pallet_offset: float = 0.20,
                nominal=(1.0, 0.0, 0.0)) -> dict[str, Any]:
    """``runs`` firmware-in-the-loop missions, seed ``seed + i``: the pallet uniformly
    within ``pallet_offset`` of ``nominal`` with a random heading (the mission is told
    where it is), the sensor / camera noise of that seed. The plant is the nominal one
    (``Sitl`` builds its World from the default parameters)."""
    results = []
    for i in range(runs):
        rng = np.random.default_rng(seed + i)
        r, a = pallet_offset * math.sqrt(rng.uniform()), rng.uniform(0.0, 2.0 * math.pi)
        pallet = (nominal[0] + r * math.cos(a), nominal[1] + r * math.sin(a), nominal[2])
        res = run(MissionPlan(pallet=pallet, pallet_yaw=float(rng.uniform(-0.5, 0.5))), SitlConfig(seed=seed + i))
        results.append(res)
    ok = [r for r in results if r["success"]]
    errs = [r["place_error_m"] for r in results if r["placed"]]
    return {"runs": runs, "successes": len(ok), "crashes": sum(r["crashed"] for r in results),
            "pallet_strikes": sum(r["pallet_strikes"] for r in results),
            "pallet_hook_touches": sum(r["pallet_hook_touches"] for r in results),
            "place_error_max_m": max(errs) if errs else float("nan"),
            "place_error_mean_m": float(np.mean(errs)) if errs else float("nan"),
            "mission_s_mean": float(np.mean([r["duration_s"] for r in results])),
            "wall_s_mean": float(np.mean([r["wall_s"] for r in results])),
            "failures": [{"seed": r["seed"], "pallet": r["pallet_start_m"], "phases": r["phases"][-3:],
                          "caught": r["caught"], "placed": r["placed"], "place_error_m": r["place_error_m"]}
                         for r in results if not r["success"]]}


if __name__ == "__main__":  # python -m aerohook.sim.sitl_mission
    import json
    res = run()
    print(json.dumps({k: v for k, v in res.items() if k != "texts"}, indent=1))
