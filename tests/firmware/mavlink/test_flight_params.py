"""The flight tunables of params.toml really tune the flight.

(a) consistency: every tunable's default (read with tomllib) equals, as the float32 the
    firmware stores, the C default it stands for (ah_ctrl_default_gains,
    ah_arm_default_gains, ah_uam_init, ah_alloc_init, ah_est_default_params through
    aerohook.core._core); with the defaults the firmware's controller holds exactly the C
    defaults, and every parameter lands in its own field (PARAM_SET -> ah_app_flight_config);
(b) behaviour in the lockstep SITL, PARAM_SET over the USB link (pymavlink), figures from
    the World's truth: halved position / velocity gains slow a 1 m step; UAM_FF by
    PARAM_SET flies exactly as SitlConfig(feedforward=...); LAND_SPEED sets the LAND
    descent rate; ESC_THR_MIN floors every armed throttle; EST_CAM_STD / EST_CAM_ATT_STD
    widen the estimator's position / attitude sigmas; refused values leave the flight
    bit for bit unchanged;
(c) the allocation's throttle range against scipy's LP solver on the independent mixer
    of params.toml's rotor geometry: thrusts inside [f(u_min), f(u_max)], roll/pitch first,
    then thrust, then yaw.
"""
from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from scipy.optimize import linprog

from aerohook.mavlink import dialect as mavlink_dialect
from aerohook import params as _params
from aerohook.core.ffi import ffi as cffi_core
from aerohook.core.ffi import lib as core
from aerohook.sim.sitl import LINK_USB, Sitl, SitlConfig
from helpers.mav_helpers import tunables

D = mavlink_dialect.load()
TOML = _params.default().to_dict()
TUNABLES = {t["name"]: t for t in tunables()}  # tomllib, not our C table


@pytest.fixture(scope="module", autouse=True)
def _fwlib(make_target):
    make_target("fwlib")


def f32(x: float) -> float:
    return float(np.float32(x))


# parameter -> (field of ah_app_flight_config_t / the C structs, indices it sets, C struct)
RP, Y, J = (0, 1), (2,), (0, 1)
MAP = {
    "ATT_P_RP": ("att_p", RP, "base"), "ATT_P_Y": ("att_p", Y, "base"),
    "RATE_P_RP": ("rate_p", RP, "base"), "RATE_P_Y": ("rate_p", Y, "base"),
    "RATE_I_RP": ("rate_i", RP, "base"), "RATE_I_Y": ("rate_i", Y, "base"),
    "RATE_D_RP": ("rate_d", RP, "base"), "RATE_D_Y": ("rate_d", Y, "base"),
    "RATE_MAX_RP": ("rate_max", RP, "base"), "RATE_MAX_Y": ("rate_max", Y, "base"),
    "POS_P_XY": ("pos_p", RP, "base"), "POS_P_Z": ("pos_p", Y, "base"),
    "VEL_P_XY": ("vel_p", RP, "base"), "VEL_P_Z": ("vel_p", Y, "base"),
    "VEL_I_XY": ("vel_i", RP, "base"), "VEL_I_Z": ("vel_i", Y, "base"),
    "VEL_MAX_XY": ("vel_max_xy", None, "base"), "VEL_MAX_Z": ("vel_max_z", None, "base"),
    "ACC_MAX_XY": ("acc_max_xy", None, "base"), "TILT_MAX": ("tilt_max", None, "base"),
    "JNT_KP": ("kp", J, "arm"), "JNT_KD": ("kd", J, "arm"), "JNT_KI": ("ki", J, "arm"),
    "JNT_VEL_MAX": ("vel_max", J, "arm"), "JNT_ACC_MAX": ("acc_max", J, "arm"),
}
FW_ARM_FIELD = {"kp": "jnt_kp", "kd": "jnt_kd", "ki": "jnt_ki", "vel_max": "jnt_vel_max", "acc_max": "jnt_acc_max"}


def c_defaults() -> dict[str, float]:
    """Every flight tunable's C default, in the parameter's unit (TILT_MAX in degrees)."""
    v = _params.default().to_c()
    uam = cffi_core.new("ah_uam_ctrl_t *")
    assert core.ah_uam_init(uam, v) == 0
    g, a = cffi_core.new("ah_ctrl_gains_t *"), cffi_core.new("ah_arm_gains_t *")
    assert core.ah_ctrl_default_gains(v, g) == 0 and core.ah_arm_default_gains(v, a) == 0
    est = cffi_core.new("ah_est_params_t *")
    core.ah_est_default_params(v, est)
    out: dict[str, float] = {}
    for name, (field, idx, which) in MAP.items():
        s = g if which == "base" else a
        vals = [getattr(s, field)] if idx is None else [getattr(s, field)[i] for i in idx]
        assert len(set(vals)) == 1, f"{name}: the C defaults differ between the axes it sets"
        out[name] = math.degrees(vals[0]) if name == "TILT_MAX" else vals[0]
        # ah_uam_init fills the controller with the same gains
        s2 = uam.base if which == "base" else uam.arm
        assert (getattr(s2, field) if idx is None else getattr(s2, field)[idx[0]]) == vals[0]
    out["UAM_FF"] = uam.ff
    out["ESC_THR_MIN"], out["ESC_THR_MAX"] = uam.alloc.u_min, uam.alloc.u_max
    out["EST_CAM_STD"], out["EST_CAM_ATT_STD"] = est.cam_pos_sigma, est.cam_att_sigma
    return out


# ---- (a) consistency -----------------------------------------------------------------

def test_old_placeholder_gains_are_gone_and_names_fit_mavlink():
    for name in ("ATT_KP", "ATT_KD", "POS_KP", "POS_KD"):
        assert name not in TUNABLES
    for name in [*MAP, "UAM_FF", "ESC_THR_MIN", "ESC_THR_MAX", "EST_CAM_STD", "EST_CAM_ATT_STD", "LAND_SPEED"]:
        assert name in TUNABLES and len(name) <= 16
    assert TUNABLES["UAM_FF"]["type"] == "int32" and TUNABLES["UAM_FF"]["max"] == 3
    assert len(TUNABLES) <= 128  # the node's per-link PARAM_VALUE queue is a 128-bit mask (node.h ParamMask)


def test_toml_defaults_are_the_c_defaults():
    for name, want in c_defaults().items():
        t = TUNABLES[name]
        got = t["default"]
        if t["type"] == "int32":
            assert got == want, name
        else:
            assert f32(got) == f32(want), f"{name}: params.toml {got} vs C {want}"
        assert t["min"] <= want <= t["max"], name


def flight_config(s: Sitl) -> dict:
    c = s.ffi.new("ah_app_flight_config_t *")
    assert s.lib.ah_app_flight_config(c) == 1
    return {k: (list(getattr(c, k)) if isinstance(getattr(c, k), s.ffi.CData) else getattr(c, k)) for k in dir(c)}


def param_set(s: Sitl, name: str, value) -> None:
    """PARAM_SET from the ground station (pymavlink) on the USB link; integers byte-wise."""
    if isinstance(value, int):
        wire, t = struct.unpack("<f", struct.pack("<i", value))[0], D.MAV_PARAM_TYPE_INT32
    else:
        wire, t = float(value), D.MAV_PARAM_TYPE_REAL32
    s.send(LINK_USB, s.gcs.param_set_encode(1, 1, name.encode(), wire, t).pack(s.gcs))


def test_firmware_flies_exactly_the_c_defaults_with_the_default_parameters():
    s = Sitl(SitlConfig(seed=0))
    fc = flight_config(s)
    v = _params.default().to_c()
    g, a = cffi_core.new("ah_ctrl_gains_t *"), cffi_core.new("ah_arm_gains_t *")
    core.ah_ctrl_default_gains(v, g)
    core.ah_arm_default_gains(v, a)
    for name, (field, idx, which) in MAP.items():
        if which == "base":
            want = getattr(g, field) if idx is None else list(getattr(g, field))
            assert fc[field] == want, name  # bit for bit: not the float32 rounding
        else:
            assert fc[FW_ARM_FIELD[field]] == list(getattr(a, field)), name
    assert fc["thrust_max"] == g.thrust_max
    d = c_defaults()
    assert fc["ff"] == d["UAM_FF"] and fc["u_min"] == d["ESC_THR_MIN"] and fc["u_max"] == d["ESC_THR_MAX"]
    assert fc["cam_pos_sigma"] == d["EST_CAM_STD"] and fc["cam_att_sigma"] == d["EST_CAM_ATT_STD"]
    assert f32(fc["land_speed"]) == f32(TUNABLES["LAND_SPEED"]["default"])
    assert fc["mission_land_speed"] == fc["land_speed"]


def test_every_parameter_lands_in_its_own_field():
    s = Sitl(SitlConfig(seed=0))
    s.keep_messages = True
    before = flight_config(s)
    want: dict[str, float] = {}
    for k, name in enumerate([*MAP, "ESC_THR_MIN", "ESC_THR_MAX", "EST_CAM_STD", "EST_CAM_ATT_STD", "LAND_SPEED"]):
        t = TUNABLES[name]
        # a distinct value inside the range for each parameter
        want[name] = f32(t["min"] + (0.2 + 0.6 * ((k * 0.37) % 1.0)) * (t["max"] - t["min"]))
        param_set(s, name, want[name])
    param_set(s, "UAM_FF", 1)
    s.run_for(0.05)
    fc = flight_config(s)
    for name, (field, idx, which) in MAP.items():
        key = field if which == "base" else FW_ARM_FIELD[field]
        w = math.radians(want[name]) if name == "TILT_MAX" else want[name]
        if idx is None:
            assert fc[key] == pytest.approx(w, rel=1e-12), name
        else:
            for i in idx:
                assert fc[key][i] == pytest.approx(w, rel=1e-12), name
            for i in set(range(len(fc[key]))) - set(idx):
                # the other axis keeps its own parameter's value
                other = next(n for n, m in MAP.items() if m[0] == field and m[1] is not None and i in m[1])
                assert fc[key][i] == pytest.approx(want[other], rel=1e-12), name
    assert fc["u_min"] == want["ESC_THR_MIN"] and fc["u_max"] == want["ESC_THR_MAX"]
    # the collective ceiling follows the throttle ceiling: thrust ~ u^2 (eq 3.24)
    assert fc["thrust_max"] == pytest.approx(before["thrust_max"] * (want["ESC_THR_MAX"] / 100.0) ** 2, rel=1e-12)
    assert fc["cam_pos_sigma"] == want["EST_CAM_STD"] and fc["cam_att_sigma"] == want["EST_CAM_ATT_STD"]
    assert fc["land_speed"] == want["LAND_SPEED"] and fc["mission_land_speed"] == want["LAND_SPEED"]
    assert fc["ff"] == 1
    # each accepted set was answered with its new value
    got = {m.param_id: m.param_value for m in s.received if m.get_type() == "PARAM_VALUE"}
    for name, value in want.items():
        assert got[name] == value, name


def test_feedforward_switch_and_uam_ff_parameter_agree():
    s = Sitl(SitlConfig(seed=0))
    s.keep_messages = True
    assert s.lib.ah_app_set_feedforward(2) == 2
    s.send(LINK_USB, s.gcs.param_request_read_encode(1, 1, b"UAM_FF", -1).pack(s.gcs))
    s.run_for(0.02)
    vals = [m for m in s.received if m.get_type() == "PARAM_VALUE" and m.param_id == "UAM_FF"]
    assert vals and all(struct.unpack("<i", struct.pack("<f", m.param_value))[0] == 2 for m in vals)
    param_set(s, "UAM_FF", 1)
    s.run_for(0.02)
    assert flight_config(s)["ff"] == 1
    assert s.lib.ah_app_set_feedforward(0xFF) == 3  # unknown bits dropped, as before


# ---- (b) behaviour in the lockstep SITL ------------------------------------------------

ARM_AT, CLIMB = 1.0, 0.5


def fly(params: dict | None = None, cfg: SitlConfig | None = None, seconds: float = 4.0, hover_z: float = 1.0,
        climb: float = CLIMB, settle: float = 2.0, target=(1.0, 0.0, 1.0), yaw: float = 0.0, joints=(0.6, 0.4),
        land: bool = False, each=None):
    """Parameters set at t = 0, take-off at ARM_AT, climb to hover_z, settle, then the
    phase: fly to target / yaw / joints, or (land) LAND mode by MAV_CMD_DO_SET_MODE.
    Returns the Sitl, the phase start [s], the time stamps and the truth xi per ms."""
    s = Sitl(cfg or SitlConfig(seed=0))
    s.keep_messages = True
    for k, v in (params or {}).items():
        param_set(s, k, v)
    start = ARM_AT + hover_z / climb + settle
    z0 = float(s.truth.xi[2])
    s.set_setpoint([0.0, 0.0, z0], 0.0)
    n = int(round((start + seconds) / 1e-3))
    k_arm, k_start = int(round(ARM_AT / 1e-3)), int(round(start / 1e-3))
    land_cmd = s.gcs.command_long_encode(1, 1, D.MAV_CMD_DO_SET_MODE, 0, D.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                         D.AH_MODE_LAND, 0, 0, 0, 0, 0)
    rows = []  # what each step is told before it: (setpoint, yaw) or None, joint target or None
    for k in range(n):
        t = k * 1e-3
        if t < start:
            sp = ((0.0, 0.0, min(hover_z, z0 + climb * (t - ARM_AT))), 0.0) if t >= ARM_AT else None
            rows.append((sp, (0.0, 0.0)))
        elif land:  # the firmware's LAND owns the setpoint from k_start
            rows.append((None, None))
        else:
            rows.append(((tuple(target), yaw), tuple(joints)))
    if each is None:  # in compiled spans: the same commands as events before their steps
        return (s, start) + _fly_spans(s, n, rows, k_arm, k_start if land and k_start * 1e-3 >= start else None,
                                      land_cmd)
    ts, xs = [], []
    for k in range(n):
        if k == k_arm:
            s.arm(True)
        if land and k == k_start and k * 1e-3 >= start:
            s.send(LINK_USB, land_cmd.pack(s.gcs))
        sp, jt = rows[k]
        if sp is not None:
            s.set_setpoint(list(sp[0]), sp[1])
        if jt is not None:
            s.set_joint_target(jt)
        tr = s.step()
        each(s)
        ts.append(k * 1e-3 + 1e-3)
        xs.append(tr.xi.copy())
    return s, start, np.array(ts), np.array(xs)


def _fly_spans(s: Sitl, n: int, rows: list, k_arm: int, k_land: int | None, land_cmd) -> tuple:
    """fly's steps in compiled spans: each step's setpoint and joint target as events
    (applied before the step, setpoint first, as the loop calls them), arming and LAND
    at span edges; the times and the truth after each step."""
    from aerohook.sim.sitl_lockstep import EVENT_DTYPE, JOINT_TARGET, SAMPLE_DTYPE, SETPOINT

    ev = []
    for k, (sp, jt) in enumerate(rows):
        if sp is not None:
            ev.append((s._steps + k, SETPOINT, 0, (*sp[0], sp[1])))
        if jt is not None:
            ev.append((s._steps + k, JOINT_TARGET, 0, (*jt, 0.0, 0.0)))
    events = np.array(ev, dtype=EVENT_DTYPE)
    samples = np.zeros(n, dtype=SAMPLE_DTYPE)
    edges = sorted({0, n, min(k_arm, n)} | ({min(k_land, n)} if k_land is not None else set()))
    for a, b in zip(edges[:-1], edges[1:]):
        if a == k_arm:
            s.arm(True)
        if a == k_land:
            s.send(LINK_USB, land_cmd.pack(s.gcs))
        s.run_steps(b - a, events, samples[a:b])
    return np.arange(n) * 1e-3 + 1e-3, samples["xi"].copy()


def rise_time(start: float, t: np.ndarray, xi: np.ndarray, distance: float = 1.0) -> float:
    """Time from the step until the truth first covers 90 % of it along x."""
    m = t > start
    reached = np.nonzero(xi[m, 0] >= 0.9 * distance)[0]
    assert reached.size, "the step never reached 90 %"
    return float(t[m][reached[0]] - start)


@pytest.fixture(scope="module")
def default_step():
    return fly()


def test_halved_position_and_velocity_gains_slow_the_step(default_step):
    _, start, t, xi = default_step
    fast = rise_time(start, t, xi)
    _, start2, t2, xi2 = fly({"POS_P_XY": f32(0.65), "VEL_P_XY": f32(1.8)}, seconds=5.0)
    slow = rise_time(start2, t2, xi2)
    # the position loop's pole sets the rise (the velocity loop is ~3x faster): half the
    # gain, about twice the time (measured 1.28 s -> 2.53 s)
    assert 1.6 * fast < slow < 2.6 * fast, (fast, slow)
    assert abs(xi2[-1, 0] - 1.0) < 0.05  # slower, but it gets there


def test_uam_ff_by_param_set_flies_as_the_sitl_config_switch(default_step):
    _, _, _, by_param = fly({"UAM_FF": 2})
    _, _, _, by_config = fly(cfg=SitlConfig(seed=0, feedforward=2))
    assert np.array_equal(by_param, by_config)  # same seed: the same flight, bit for bit
    # and the switch mattered: without the base feed-forward the arm's move shows
    assert np.abs(by_param - default_step[3]).max() > 1e-3


def test_refused_values_leave_the_flight_unchanged(default_step):
    s, _, _, xi = fly({"POS_P_XY": 50.0, "VEL_P_XY": float("nan"), "UAM_FF": 7, "ESC_THR_MAX": 20.0})
    assert np.array_equal(xi, default_step[3])
    texts = [m.text for m in s.received if m.get_type() == "STATUSTEXT"]
    for name in ("POS_P_XY", "VEL_P_XY", "UAM_FF", "ESC_THR_MAX"):
        assert any(x.startswith(f"{name} refused") for x in texts), texts
    echoed = {m.param_id: m.param_value for m in s.received if m.get_type() == "PARAM_VALUE"}
    assert echoed["POS_P_XY"] == f32(1.3) and echoed["ESC_THR_MAX"] == 100.0  # the old values


def land_rate(speed: float | None) -> float:
    s, start, t, xi = fly({} if speed is None else {"LAND_SPEED": speed}, seconds=4.0, hover_z=2.0, climb=0.8,
                          settle=1.0, land=True)
    assert s.diag()["mode"] == D.AH_MODE_LAND
    z = xi[:, 2]
    # after the 1.5 s transient of the position / velocity loops, down to 12 cm above touchdown
    m = (t > start + 1.5) & (z > 0.45)
    assert m.sum() > 500
    return float(-np.polyfit(t[m], z[m], 1)[0])


def test_land_speed_sets_the_descent_rate():
    default = land_rate(None)
    fast = land_rate(0.5)
    assert default == pytest.approx(TUNABLES["LAND_SPEED"]["default"], abs=0.02)  # measured 0.298
    assert fast == pytest.approx(0.5, abs=0.025)                                  # measured 0.495


def test_esc_thr_min_floors_every_armed_throttle():
    def lowest(params):
        low, steps = [], [0]

        def grab(s):
            steps[0] += 1
            if steps[0] % 2 == 0:  # the controller runs at 500 Hz
                d = s.diag()
                if d["armed"] and d["control_steps"] > 0:  # from the first armed control step
                    low.append(float(d["throttle_cmd"].min()))
        # a 90 deg yaw step: the yaw torque saturates the allocation, driving two rotors down
        fly(params, seconds=2.0, target=(0.0, 0.0, 1.0), yaw=math.radians(90.0), joints=(0.0, 0.0), each=grab)
        return np.array(low)

    default = lowest({})
    floored = lowest({"ESC_THR_MIN": 10.0})
    assert (default < 10.0).sum() > 50  # without the floor the yaw step goes below 10 %
    assert floored.size > 1000 and floored.min() >= f32(10.0) - 1e-9


def test_est_cam_std_widens_the_estimators_sigmas():
    def sigmas(params):
        s = Sitl(SitlConfig(seed=0))  # on the ground, disarmed: the estimator fuses the 30 Hz camera
        for k, v in params.items():
            param_set(s, k, v)
        s.run_for(4.0)
        d = s.diag()
        return d["pos_std"], d["att_std"]

    pos0, att0 = sigmas({})
    pos1, att1 = sigmas({"EST_CAM_STD": 0.05, "EST_CAM_ATT_STD": 0.05})  # 5x the defaults (0.01 m, 0.01 rad)
    # the camera is the estimator's only position aid and its main attitude aid: its
    # sigmas follow (measured 4.6-5.0x for the position, 3.3-4.6x for the attitude)
    assert np.all(pos1 > 2.5 * pos0), (pos0, pos1)
    assert np.all(att1 > 2.5 * att0), (att0, att1)


# ---- (c) the allocation's throttle range, against scipy's LP solver --------------------

def mixer() -> np.ndarray:
    """[T, tx, ty, tz] = A f from params.toml's rotor geometry (SPEC rotor convention)."""
    r = TOML["rotors"]
    pos, spin = np.array(r["positions"]), np.array(r["spin"], dtype=float)
    return np.vstack([np.ones(4), pos[:, 1], -pos[:, 0], -spin * r["k_tau"] / r["k_t"]])


def rotor_thrust(u: float, battery_v: float) -> float:
    r = TOML["rotors"]
    kr = r["k_r"] * (battery_v / r["battery_nominal"] if battery_v > 0 else 1.0)
    return r["k_t"] * (kr * u) ** 2


def lp(c, a_eq, b_eq, bounds):
    res = linprog(c, A_eq=a_eq, b_eq=b_eq, bounds=bounds, method="highs")
    return res.x if res.status == 0 else None


@pytest.mark.parametrize("u_min,u_max,battery_v", [(10.0, 100.0, 0.0), (15.0, 80.0, 14.0), (25.0, 70.0, 16.8)])
def test_allocation_keeps_the_range_and_its_priorities(u_min, u_max, battery_v):
    A = mixer()
    al = cffi_core.new("ah_alloc_t *")
    assert core.ah_alloc_init(al, _params.default().to_c()) == 0
    al.u_min, al.u_max = u_min, u_max
    fmin, fmax = rotor_thrust(u_min, battery_v), rotor_thrust(u_max, battery_v)
    out = cffi_core.new("ah_alloc_result_t *")
    rng = np.random.default_rng(int(u_min))
    kinds = {"exact": 0, "yaw": 0, "shifted": 0, "rp": 0}
    for _ in range(120):
        w = np.array([rng.uniform(0.0, 60.0), *rng.uniform(-1.5, 1.5, 2), rng.uniform(-1.0, 1.0)])
        assert core.ah_alloc_solve(al, cffi_core.new("double[4]", w.tolist()), battery_v, out) == 0
        f = np.array(list(out.f))
        ach = np.array(list(out.achieved))
        assert np.all(f >= fmin * (1 - 1e-12)) and np.all(f <= fmax * (1 + 1e-12))
        assert np.all(np.array(list(out.u)) >= u_min - 1e-9) and np.all(np.array(list(out.u)) <= u_max + 1e-9)
        bounds = [(fmin, fmax)] * 4
        # 1. which collective thrusts carry the requested roll/pitch (yaw 0)?
        a_rp, b_rp = A[1:4], np.array([w[1], w[2], 0.0])
        lo, hi = lp(A[0], a_rp, b_rp, bounds), lp(-A[0], a_rp, b_rp, bounds)
        if lo is None:
            # roll/pitch cannot fit: the largest fraction r of them that does, direction kept
            assert out.flags & core.AH_ALLOC_RP_REDUCED
            x = lp(np.r_[np.zeros(4), -1.0], np.c_[a_rp, -b_rp], np.zeros(3), bounds + [(0.0, 1.0)])
            r = x[4]
            np.testing.assert_allclose(ach[1:3], r * w[1:3], atol=1e-6)
            kinds["rp"] += 1
            continue
        assert not out.flags & core.AH_ALLOC_RP_REDUCED
        t_use = float(np.clip(w[0], A[0] @ lo, A[0] @ hi))
        np.testing.assert_allclose(ach[1:3], w[1:3], atol=1e-9)       # roll/pitch first, exactly
        assert ach[0] == pytest.approx(t_use, abs=1e-7)                # then the closest thrust
        # 2. then the largest share s of the yaw torque
        a_y = np.vstack([A[0:3], A[3]])
        x = lp(np.r_[np.zeros(4), -1.0], np.c_[a_y, [0.0, 0.0, 0.0, -w[3]]], np.array([t_use, w[1], w[2], 0.0]),
               bounds + [(0.0, 1.0)])
        assert x is not None
        assert ach[3] == pytest.approx(x[4] * w[3], abs=1e-7)
        kinds["exact" if out.flags == 0 else "shifted" if out.flags & core.AH_ALLOC_THRUST_SHIFTED else "yaw"] += 1
    # the sample really exercised the range: shifted thrust and reduced yaw both occurred
    assert kinds["shifted"] > 5 and kinds["yaw"] + kinds["shifted"] > 10, kinds


def test_default_range_allocation_is_unchanged():
    # ah_alloc_init's 0..100 %: the thrust floor is exactly 0 and the ceiling f_max
    al = cffi_core.new("ah_alloc_t *")
    assert core.ah_alloc_init(al, _params.default().to_c()) == 0
    assert (al.u_min, al.u_max) == (0.0, 100.0)
    out = cffi_core.new("ah_alloc_result_t *")
    assert core.ah_alloc_solve(al, [0.0, 0.0, 0.0, 0.0], 0.0, out) == 0
    assert list(out.f) == [0.0] * 4 and list(out.u) == [0.0] * 4
    assert core.ah_alloc_throttle(al, 1e9, 0.0) == 100.0


@pytest.mark.parametrize("speed", [None, 0.5])
def test_land_touches_down_at_the_land_speed_stays_down_and_disarms_on_the_ground(speed):
    """LAND from 2 m: the descent ramps up (no overshoot of LAND_SPEED beyond 10 %), the
    feet touch at LAND_SPEED, the rotors go to idle once it is still on the ground (no
    integrator wind-up lifting it off again), and the disarm comes after touchdown —
    never in the air (an unsigned-time wrap once disarmed it 15 cm up)."""
    want = TUNABLES["LAND_SPEED"]["default"] if speed is None else speed
    log = []

    def each(s):
        if s._steps % 10 == 0:
            d = s.diag_brief()
            log.append((s.t_us * 1e-6, float(s.truth.xi[2]), float(s.truth.nu[2]), d["armed"],
                        bool(s.truth.foot_contact.any()), float(s.diag()["throttle_cmd"].max())))

    s, start, t, xi = fly({} if speed is None else {"LAND_SPEED": speed}, seconds=9.0, hover_z=2.0, climb=0.8,
                          settle=1.0, land=True, each=each)
    rows = [r for r in log if r[0] > start]
    i_touch = next(i for i, r in enumerate(rows) if r[4])
    air, ground = rows[:i_touch], rows[i_touch:]
    assert all(r[3] for r in air)                                   # armed all the way down
    assert -min(r[2] for r in air) < 1.1 * want                      # descent rate overshoot < 10 %
    assert -air[-1][2] == pytest.approx(want, rel=0.1)               # touchdown at LAND_SPEED
    rest = ground[-1][1]
    assert max(r[1] for r in ground) < rest + 0.005                  # stays down
    t_dis = next(r[0] for r in ground if not r[3]) - ground[0][0]
    assert 1.0 < t_dis < 3.0, t_dis                                  # the node's 2 s on the ground (from 15 cm up)
    idle = [r[5] for r in ground if 0.5 < r[0] - ground[0][0] and r[3]]
    assert idle and max(idle) == 0.0                                 # rotors at idle (ESC_THR_MIN = 0)
