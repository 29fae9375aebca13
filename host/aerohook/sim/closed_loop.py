"""Closed-loop scenarios without the firmware process: World (truth) -> controller
(aerohook.uam_control, C core ah_uam_ctrl.c) -> throttles / joint currents -> World,
with the firmware's pick-and-place mission (aerohook.fw.mission over
build/host/libah_fw.so) or a plain setpoint function driving the setpoints.

Rates: controller and mission at 500 Hz, world at 1 kHz (``ah_world_run`` with the
commands held for two steps). The controller sees the true state, or with
``estimator=True`` the UKF (aerohook.estimator) fed by the seeded sensor models of
ah_sensors.h (IMU at the control rate, encoders, baro, mag, camera). The hot loop
calls the C functions directly on the wrappers' cffi structs (no per-step
dataclasses or array copies): a 45 s mission costs about a second.

``perturbed_params`` builds the Monte Carlo plant (masses, inertias, k_t scaled);
the controller always keeps the nominal parameter set."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .. import params as _params
from ..core.ffi import check, ffi, lib
from .plant import PlantConfig
from ..uam_control import UamController
from .world import Wind, World

__all__ = ["perturbed_params", "ClosedLoop", "Run", "MissionRun", "run_mission", "DT_CTRL", "DT_WORLD"]

DT_CTRL, DT_WORLD = 0.002, 0.001
_HOOK_BIT = lib.AH_WORLD_PALLET_CONTACT_HOOK
_N_WORLD = int(round(DT_CTRL / DT_WORLD))


def perturbed_params(rng: np.random.Generator, rel: float = 0.10, base: "_params.Params | None" = None,
                     pallet: bool = True) -> tuple["_params.Params", dict[str, Any]]:
    """Every body's mass and inertia (one factor per body and quantity), k_t and the
    pallet mass scaled by independent uniform factors in [1 - rel, 1 + rel]."""
    base = base or _params.default()
    d = base.to_dict()
    factors: dict[str, Any] = {"mass": [], "inertia": []}
    for b in d["bodies"]:
        fm, fi = rng.uniform(1 - rel, 1 + rel, 2)
        b["mass"] = float(b["mass"]) * fm
        b["inertia"] = (np.asarray(b["inertia"], float) * fi).tolist()
        factors["mass"].append(float(fm))
        factors["inertia"].append(float(fi))
    factors["k_t"] = float(rng.uniform(1 - rel, 1 + rel))
    d["rotors"]["k_t"] = float(d["rotors"]["k_t"]) * factors["k_t"]
    if pallet and "pallet" in d:
        factors["pallet_mass"] = float(rng.uniform(1 - rel, 1 + rel))
        d["pallet"]["mass"] = float(d["pallet"]["mass"]) * factors["pallet_mass"]
    return _params.Params.from_dict(d), factors


@dataclass
class Run:
    """Records at ``log_every`` control periods (numpy arrays), plus the events."""

    t: np.ndarray
    xi: np.ndarray
    nu: np.ndarray
    sp_pos: np.ndarray
    sp_yaw: np.ndarray
    sp_joints: np.ndarray
    phase: np.ndarray              # mission phase index (-1 without a mission)
    pallet_pos: np.ndarray
    pallet_carried: np.ndarray
    est_err: np.ndarray            # estimated - true base position (zeros on the true state)
    max_tilt: float                # [rad] over the whole run (every control period)
    max_touch_speed: float         # largest base speed while a foot touched the ground [m/s]
    error: str = ""                # a C step that failed (NaN, range) ends the run
    extra: dict[str, Any] = field(default_factory=dict)
    # touches begun on the resting pallet's body (an obstacle, ah_world.h), sampled at the control rate
    pallet_strikes: int = 0        # by a foot: a crash-level failure
    pallet_hook_touches: int = 0   # by the hook: recorded, no crash
    landed_on_pallet: bool = False  # a foot on the pallet's body at the end


class ClosedLoop:
    """World + controller (+ optional estimator and mission), stepped in C-speed chunks.

    ``plant_params`` drives the World (truth), ``ctrl_params`` the controller and the
    estimator (nominal). ``pallet_pos=None`` flies without a pallet."""

    def __init__(self, plant_params: "_params.Params | None" = None, ctrl_params: "_params.Params | None" = None,
                 *, wind: Wind | None = None, seed: int = 0, pallet_pos=(1.0, 0.0, 0.0), pallet_yaw: float = 0.0,
                 estimator: bool = False, base_ff: bool = True, sensor_models: dict[str, Any] | None = None,
                 est_config: dict[str, Any] | None = None):
        self.ctrl_params = ctrl_params or _params.default()
        self.plant_params = plant_params or self.ctrl_params
        self.world = World(self.plant_params, PlantConfig(joint_input="current"), wind=wind, seed=seed,
                           pallet=pallet_pos is not None, pallet_pos=pallet_pos or (1.0, 0.0, 0.0),
                           pallet_yaw=pallet_yaw)
        self.ctl = UamController(self.ctrl_params, base_ff=base_ff)
        self.estimator = None
        # overrides of ah_est's defaults (ah_est.c), e.g. {"gating": False}
        self.est_config = dict(est_config or {})
        if estimator:
            self._init_estimator(seed, sensor_models or {})
        w = self.world
        # raw cffi handles of the wrappers (the hot path bypasses their per-call checks)
        self._w, self._win, self._tr = w._w, w._in, w._tr
        self._cfg, self._cst, self._sp, self._cout = self.ctl.config, self.ctl._state, self.ctl._sp, self.ctl._out
        self._xi_est = ffi.new("double[9]")
        self._nu_est = ffi.new("double[8]")

    # ---- estimator -----------------------------------------------------------------
    def _init_estimator(self, seed: int, models: dict[str, Any]) -> None:
        from ..estimator import Estimator
        from .sensors import SimulatedSensors, schedule
        self.estimator = Estimator(self.ctrl_params, **self.est_config)
        self.sensors = SimulatedSensors(DT_CTRL, seed + 7919, self.ctrl_params, **models)
        self._sched_fn = schedule
        self._est_rows = np.zeros((2, lib.AH_SIM_TRUTH_COLS))
        self._est_sched = np.zeros(2, dtype=np.uint8)

    def _truth_row(self, row: np.ndarray) -> None:
        p = self._w.plant
        tr = self._tr
        row[0:3] = list(p.xi)[0:3]
        row[3:7] = list(p.xi)[3:7]
        row[7:10] = list(p.nu)[0:3]
        row[10:12] = list(p.xi)[7:9]
        row[12:14] = list(p.nu)[6:8]
        row[14:17] = list(tr.omega_B)
        row[17:20] = list(tr.specific_force_B)

    def _estimate(self, sched_bits: int) -> bool:
        """One IMU period through the C sensor models + UKF; fills the estimated xi/nu."""
        rows = self._est_rows
        rows[0] = rows[1]
        self._truth_row(rows[1])
        self._est_sched[1] = sched_bits
        e, prm = self.estimator.c_state
        got = lib.ah_sim_run(self.sensors.c, e, prm, self.sensors._rng, ffi.cast("double *", ffi.from_buffer(rows)),
                             ffi.cast("uint8_t *", ffi.from_buffer(self._est_sched)), 2, 1000000, ffi.NULL, ffi.NULL,
                             ffi.NULL)
        if got < 0:
            return False
        x, q = e.x, e.q   # error-state layout of ah_est.h: p 3:6, v 6:9, theta 9:11, theta_dot 11:13, b_g 16:19
        xe, ne = self._xi_est, self._nu_est
        om, bg = self._tr.omega_B, self.sensors.c.imu_state.b_g
        for i in range(3):
            xe[i] = x[3 + i]
            ne[i] = x[6 + i]
            # body rates as the firmware forms them: gyro - estimated bias (the gyro's
            # white noise left out: the rate loop filters it)
            ne[3 + i] = om[i] + bg[i] - x[16 + i]
        for i in range(4):
            xe[3 + i] = q[i]
        xe[7], xe[8], ne[6], ne[7] = x[9], x[10], x[11], x[12]
        return all(math.isfinite(xe[i]) for i in range(9)) and all(math.isfinite(ne[i]) for i in range(8))

    # ---- start ---------------------------------------------------------------------
    def place_on_ground(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> None:
        self.world.place_on_ground(x, y)
        if yaw:
            xi = self.world.xi
            xi[3:7] = [math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)]
            self.world.set_state(xi)
        self._prime()

    def hover(self, position=(0.0, 0.0, 1.0), yaw: float = 0.0, joints=(0.0, 0.0)) -> None:
        """Start in the air at rest, rotors at the nominal trim speed."""
        xi = np.zeros(9)
        xi[0:3] = position
        xi[3:7] = [math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)]
        xi[7:9] = joints
        d = self.plant_params.to_dict()
        w_trim = math.sqrt(self.plant_params.total_mass * d["gravity"] / 4.0 / d["rotors"]["k_t"])
        self.world.set_state(xi, np.zeros(8), w_trim)
        self._prime()

    def _prime(self) -> None:
        self.ctl.reset()
        check(lib.ah_world_truth(self._w, self._win, self._tr), "ah_world_truth")
        if self.estimator is not None:
            from ..estimator import Estimator
            xi = self.world.xi
            x0 = np.zeros(lib.AH_EST_N)
            x0[3:6], x0[9:11] = xi[0:3], xi[7:9]
            self.estimator = Estimator(self.ctrl_params, q0=xi[3:7], x0=x0, **self.est_config)
            self._truth_row(self._est_rows[1])

    # ---- the loop --------------------------------------------------------------------
    def run(self, seconds: float, setpoint: Callable[[float, "ClosedLoop"], tuple] | None = None, *,
            mission: Any = None, log_every: int = 5, f_ext: Callable[[float], Any] | None = None,
            stop: Callable[["ClosedLoop", int], bool] | None = None,
            health: Callable[[float], tuple[bool, bool]] | None = None) -> Run:
        """Fly for ``seconds``. Setpoints come from ``mission`` (an aerohook.fw.mission
        Mission, already started) or ``setpoint(t, loop) -> (pos, yaw, joints[, vel])``.
        ``stop(loop, phase)`` may end the run early (checked at each record);
        ``health(t) -> (est_ok, link_ok)`` injects estimator / link faults into the mission."""
        n = int(round(seconds / DT_CTRL))
        m = n // log_every + 2   # records at k % log_every == 0 plus the final state
        rec = {k: np.zeros((m,) + s) for k, s in (("t", ()), ("xi", (9,)), ("nu", (8,)), ("sp_pos", (3,)),
                                                   ("sp_yaw", ()), ("sp_joints", (2,)), ("phase", ()),
                                                   ("pallet_pos", (3,)), ("pallet_carried", ()),
                                                   ("est_err", (3,)))}
        w, win, tr, plant = self._w, self._win, self._tr, self._w.plant
        cfg, cst, sp, cout = self._cfg, self._cst, self._sp, self._cout
        xi_c, nu_c = (plant.xi, plant.nu) if self.estimator is None else (self._xi_est, self._nu_est)
        sched = None
        if self.estimator is not None:
            sched = self._sched_fn(n + 1, DT_CTRL, {"enc": 100.0, "baro": 25.0, "mag": 50.0, "cam": 30.0})
        ustep, wrun = lib.ah_uam_step, lib.ah_world_run
        # the mission's load inference wants the vertical acceleration: the truth's on the
        # true state, none (0: unknown, the mission's low-pass copes) with the estimator
        accel_z = (lambda tr: tr.nu_dot[2]) if self.estimator is None else (lambda tr: 0.0)
        max_tilt, max_touch = 0.0, 0.0
        strikes, hook_touches, pallet_was = 0, 0, 0
        armed, phase = True, -1
        sp_vel = (0.0, 0.0, 0.0)
        zero4 = [0.0, 0.0, 0.0, 0.0]
        k_rec, err = 0, ""
        thrust_z = float("nan")
        for k in range(n):
            t = w.plant.t
            if self.estimator is not None and not self._estimate(int(sched[k + 1])):
                err = "estimator produced NaN"
                break
            if mission is not None:
                q = xi_c
                est_ok, link_ok = health(t) if health is not None else (True, True)
                thrust_z = cout.wrench[0] * (1.0 - 2.0 * (q[4] * q[4] + q[5] * q[5])) if k else float("nan")
                phase = mission.step_fast(int(round(t * 1e6)), [xi_c[0], xi_c[1], xi_c[2]], [nu_c[0], nu_c[1], nu_c[2]],
                                          [xi_c[7], xi_c[8]], thrust_z, accel_z(tr), est_ok, link_ok)
                o = mission._out
                sp.p, sp.v, sp.joint_target = o.pos, o.vel, o.joints
                sp.yaw = o.yaw
                armed = bool(o.armed)
            elif setpoint is not None:
                s = setpoint(t, self)
                sp.p, sp.yaw, sp.joint_target = list(s[0]), float(s[1]), list(s[2])
                sp.v = list(s[3]) if len(s) > 3 else sp_vel
            if armed:
                st = ustep(cfg, cst, sp, xi_c, nu_c, DT_CTRL, 0.0, cout)
                if st < 0:
                    err = f"ah_uam_step status {st}"
                    break
                ffi.memmove(win.throttle, cout.throttle, 32)
                ffi.memmove(win.joint_cmd, cout.joint_current, 16)
            else:
                lib.ah_uam_reset(cst)
                win.throttle = zero4
                win.joint_cmd = [0.0, 0.0]
            if f_ext is not None:
                win.f_ext_W = list(f_ext(t))
            st = wrun(w, win, DT_WORLD, _N_WORLD, tr)
            if st < 0:
                err = f"ah_world_run status {st}"
                break
            # tilt = angle between z_B and z_W: cos = 1 - 2 (qx^2 + qy^2)
            c = 1.0 - 2.0 * (plant.xi[4] ** 2 + plant.xi[5] ** 2)
            if c < 0.9:   # cheap test first: only tilts beyond ~26 deg are computed
                max_tilt = max(max_tilt, math.acos(max(-1.0, min(1.0, c))))
            if tr.foot_contact[0] or tr.foot_contact[1] or tr.foot_contact[2] or tr.foot_contact[3]:
                v = math.sqrt(plant.nu[0] ** 2 + plant.nu[1] ** 2 + plant.nu[2] ** 2)
                max_touch = max(max_touch, v)
            pc = tr.pallet_contact
            if pc != pallet_was:   # rising edges: feet bits 0-3, hook bit 4
                strikes += bool(pc & 15 and not pallet_was & 15)
                hook_touches += bool(pc & _HOOK_BIT and not pallet_was & _HOOK_BIT)
                pallet_was = pc
            if k % log_every == 0:
                self._record(rec, k_rec, phase, xi_c)
                k_rec += 1
                if stop is not None and stop(self, phase):
                    break
        if f_ext is not None:
            win.f_ext_W = [0.0, 0.0, 0.0]   # the push belongs to this run only
        if not err and (k_rec == 0 or rec["t"][k_rec - 1] != plant.t):   # the final state, once
            self._record(rec, k_rec, phase, xi_c)
            k_rec += 1
        out = {k: v[:k_rec] for k, v in rec.items()}
        if max_tilt == 0.0:
            max_tilt = float(np.max(np.arccos(np.clip(1 - 2 * (out["xi"][:, 4] ** 2 + out["xi"][:, 5] ** 2), -1, 1)),
                                    initial=0.0))
        return Run(max_tilt=max_tilt, max_touch_speed=max_touch, error=err, pallet_strikes=strikes,
                   pallet_hook_touches=hook_touches, landed_on_pallet=bool(pallet_was & 15), **out)

    def _record(self, rec: dict[str, np.ndarray], i: int, phase: int, xi_c) -> None:
        p, pl, sp = self._w.plant, self._w.pallet, self._sp
        rec["t"][i] = p.t
        rec["xi"][i] = list(p.xi)
        rec["nu"][i] = list(p.nu)
        rec["sp_pos"][i] = list(sp.p)
        rec["sp_yaw"][i] = sp.yaw
        rec["sp_joints"][i] = list(sp.joint_target)
        rec["phase"][i] = phase
        rec["pallet_pos"][i] = list(pl.pos_W)
        rec["pallet_carried"][i] = pl.carried
        rec["est_err"][i] = [xi_c[j] - p.xi[j] for j in range(3)]


# ---- the pick-and-place mission ------------------------------------------------------------

@dataclass
class MissionRun:
    success: bool
    cause: str                    # "" on success, else why it failed
    caught: bool
    carried: bool
    placed: bool
    place_error: float            # horizontal distance of the pallet from the place target [m]
    crashed: bool
    final_phase: str
    abort: str
    duration: float               # simulated [s]
    run: Run
    factors: dict[str, Any] = field(default_factory=dict)
    pallet_strikes: int = 0       # feet touching the resting pallet's body (counted as a crash)
    pallet_hook_touches: int = 0  # the hook touching it (no crash)


def hook_drop(params: "_params.Params") -> float:
    """Hook below the base CoM with the arm hanging (theta = 0), from the kinematics."""
    k = ffi.new("ah_kin_t *")
    xi = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    check(lib.ah_kinematics(params.to_c(), xi, k), "ah_kinematics")
    return -float(k.hook_W[2])


def run_mission(seed: int = 0, *, perturb: float = 0.10, pallet_offset: float = 0.20, place=(0.0, 1.0, 0.0),
                pallet_nominal=(1.0, 0.0, 0.0), estimator: bool = False, wind: Wind | None = None,
                full: bool = True, max_seconds: float = 90.0, place_tol: float = 0.10,
                mission_config: dict[str, float] | None = None, description: dict[str, Any] | None = None,
                events: Callable[[float, Any], None] | None = None,
                health: Callable[[float], tuple[bool, bool]] | None = None,
                plant_params: "_params.Params | None" = None, pallet_pos=None,
                on_loop: Callable[[ClosedLoop], None] | None = None) -> MissionRun:
    """One pick-and-place: the plant perturbed by ``perturb`` (relative), the pallet
    put at a uniformly random point within ``pallet_offset`` of the nominal (the
    mission is told where: the perception of the pallet is not part of this test),
    the mission from the firmware library flying it. ``full=False`` ends the run once
    the hook is out of the loop again and the vehicle has climbed (the landing is
    then not simulated).

    A campaign that draws its own randomization passes ``plant_params`` (the World's
    plant instead of the perturbed one), ``pallet_pos`` (instead of the drawn point)
    and ``on_loop`` (called with the ClosedLoop before it flies, e.g. to scale the
    sensor models); the seed's draws are made either way, so other runs are unchanged."""
    from ..fw.mission import ABORTS, PHASES, Mission

    rng = np.random.default_rng(seed)
    nominal = _params.default()
    plant_p, factors = perturbed_params(rng, perturb, nominal) if perturb > 0 else (nominal, {})
    r, a = pallet_offset * math.sqrt(rng.uniform()), rng.uniform(0.0, 2.0 * math.pi)
    pallet = np.asarray(pallet_nominal, float) + [r * math.cos(a), r * math.sin(a), 0.0]
    if plant_params is not None:
        plant_p, factors = plant_params, {}
    if pallet_pos is not None:
        pallet = np.asarray(pallet_pos, float)
    factors["pallet_offset"] = [float(pallet[0] - pallet_nominal[0]), float(pallet[1] - pallet_nominal[1])]
    loop = ClosedLoop(plant_p, nominal, seed=seed, pallet_pos=tuple(pallet), estimator=estimator, wind=wind)
    if on_loop is not None:
        on_loop(loop)
    loop.place_on_ground()
    drop = hook_drop(nominal)
    mis = Mission(**(mission_config or {}))
    xi0 = loop.world.xi
    desc = {"pallet": pallet.tolist(), "place": list(place), "hook_drop": drop,
            "pallet_mass": float(nominal.to_dict()["pallet"]["mass"]), **(description or {})}
    started = mis.start(desc, int(round(loop.world.t * 1e6)), xi0[0:3], joints=xi0[7:9])
    if started != "ok":
        raise ValueError(f"the mission did not start: {started}")
    i_ret, i_done = PHASES.index("return"), PHASES.index("done")

    def stop(lp: ClosedLoop, phase: int) -> bool:
        if events is not None:
            events(lp.world.t, mis)
        if phase == i_done:
            return True
        return not full and phase == i_ret and lp._w.plant.xi[2] > desc.get("cruise_alt", 1.0) - 0.2

    run = loop.run(max_seconds, mission=mis, stop=stop, health=health)
    w = loop.world
    carried_z = run.pallet_pos[run.pallet_carried > 0, 2]
    caught = w.n_catches > 0
    carried = caught and carried_z.size > 0 and float(carried_z.max()) > 0.1
    pal = np.array(list(w._w.pallet.pos_W))
    placed = (not w.pallet_carried) and w.n_releases > 0 and abs(pal[2] - w.ground_z) < 1e-6
    err_xy = float(np.hypot(pal[0] - place[0], pal[1] - place[1]))
    crashed = (bool(run.error) or run.max_tilt > math.radians(45.0) or run.max_touch_speed > 1.0
               or run.pallet_strikes > 0)   # a foot on the resting pallet's body
    out = mis.output()
    finished = out.phase == "done" and out.success if full else out.phase in ("return", "land", "done")
    cause = ""
    if crashed:
        cause = (f"crash: {run.error}" if run.error else
                 "crash: landed on the pallet" if run.landed_on_pallet else
                 f"crash: a foot struck the pallet ({run.pallet_strikes}x)" if run.pallet_strikes else
                 f"crash: tilt {math.degrees(run.max_tilt):.0f} deg, touchdown {run.max_touch_speed:.2f} m/s")
    elif not caught:
        cause = f"pallet not caught (mission {out.phase}, abort {out.abort})"
    elif not carried:
        cause = "pallet caught but not lifted"
    elif not placed:
        cause = f"pallet not placed (mission {out.phase}, abort {out.abort}, carried {w.pallet_carried})"
    elif err_xy > place_tol:
        cause = f"placed {err_xy * 100:.1f} cm from the target"
    elif not finished:
        cause = f"mission ended in {out.phase} (abort {out.abort})"
    return MissionRun(success=not cause, cause=cause, caught=caught, carried=carried, placed=placed,
                      place_error=err_xy, crashed=crashed, final_phase=out.phase, abort=out.abort,
                      duration=float(run.t[-1]) if run.t.size else 0.0, run=run, factors=factors,
                      pallet_strikes=run.pallet_strikes, pallet_hook_touches=run.pallet_hook_touches)
