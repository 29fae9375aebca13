"""Closed loop: the manipulator-aware controller (aerohook.uam_control, C core
ah_uam_ctrl.c) flying the full multibody C plant (aerohook.sim.plant: RK4 at 1 kHz,
rotor lag, drag, joint friction, servo deadband, joint limits, current-mode
joints), controller at 500 Hz on the TRUE state (no estimator, no sensor noise,
no camera faults: those belong to the SITL tests with the firmware in the loop).

Assertions are physical: position / yaw errors against the setpoint, settling and
overshoot from the response itself, trapezoid timing from d / v + v / a, the
inverse-dynamics feed-forward against Pinocchio (tests/helpers/pin_model.py)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from helpers import pin_model
from aerohook import params
from aerohook.core.ffi import CoreError
from aerohook.sim.plant import Plant, PlantConfig
from aerohook.uam_control import UamController

P = params.default()
D = P.to_dict()
MASS, G = P.total_mass, D["gravity"]
K_T, K_R = D["rotors"]["k_t"], D["rotors"]["k_r"]
DT_CTRL, DT_PLANT = 0.002, 0.001


def trim_speeds() -> np.ndarray:
    """Rotor speeds of a trimmed hover with the arm hanging: rotor i at s_i makes
    k_t w_i^2 up and -d_i k_tau w_i^2 of yaw; solve for thrust m g and zero torque
    about the base CoM (eqs 3.23-3.30 written out here from the parameter file)."""
    r = D["rotors"]
    s, d = np.asarray(r["positions"], float), np.asarray(r["spin"], float)
    a = np.vstack([np.ones(4), s[:, 1], -s[:, 0], -d * r["k_tau"] / K_T])
    f = np.linalg.solve(a, [MASS * G, 0.0, 0.0, 0.0])
    return np.sqrt(f / K_T)


def make_plant(theta=(0.0, 0.0), r=(0.0, 0.0, 0.0), yaw: float = 0.0) -> Plant:
    xi = np.zeros(9)
    xi[:3] = r
    xi[3:7] = np.roll(Rotation.from_euler("z", yaw).as_quat(), 1)
    xi[7:9] = theta
    return Plant(P, PlantConfig(joint_input="current"), xi=xi, nu=np.zeros(8), rotor_w=trim_speeds())


def yaw_of(q_wxyz: np.ndarray) -> float:
    return float(Rotation.from_quat(np.roll(q_wxyz, -1)).as_euler("ZYX")[0])


def fly(plant: Plant, ctl: UamController, seconds: float, *, position=(0.0, 0.0, 0.0), yaw: float = 0.0,
        joints=lambda t: (0.0, 0.0), f_ext=lambda t: (0.0, 0.0, 0.0), on_step=None) -> dict[str, np.ndarray]:
    """Controller at 500 Hz, plant at 1 kHz with the commands held (zero-order hold)."""
    n = int(round(seconds / DT_CTRL))
    t = np.arange(n) * DT_CTRL
    xi, nu, ref = np.empty((n, 9)), np.empty((n, 8)), np.empty((n, 2))
    for k in range(n):
        cmd = ctl.step(plant.xi, plant.nu, DT_CTRL, position=position, yaw=yaw, joint_targets=joints(t[k]))
        if on_step is not None:
            on_step(t[k], cmd)
        plant.step(cmd.throttles, cmd.joint_currents, dt=DT_PLANT, n=int(round(DT_CTRL / DT_PLANT)),
                   f_ext_W=f_ext(t[k]))
        xi[k], nu[k], ref[k] = plant.xi, plant.nu, cmd.joint_ref
    return {"t": t, "xi": xi, "nu": nu, "ref": ref}


def wrapped(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


# ---- hover ------------------------------------------------------------------------------

def test_hover_30_s_with_the_arm_out():
    """Arm held out (joint 2 at 45 deg: CoM off the thrust axis, gravity torque on the
    base), yaw 45 deg: position RMS < 3 cm, yaw error < 2 deg over 30 s."""
    theta = (np.deg2rad(30.0), np.deg2rad(45.0))
    yaw = np.deg2rad(45.0)
    h = fly(make_plant(theta, yaw=yaw), UamController(P), 30.0, yaw=yaw, joints=lambda t: theta)
    err = np.linalg.norm(h["xi"][:, :3], axis=1)
    rms = float(np.sqrt(np.mean(err ** 2)))
    yaw_err = np.abs(wrapped(np.array([yaw_of(q) for q in h["xi"][:, 3:7]]) - yaw))
    assert rms < 0.03, rms
    assert yaw_err.max() < np.deg2rad(2.0), np.rad2deg(yaw_err.max())
    # the joints hold their targets against gravity (joint 2 carries link 2's moment)
    assert np.abs(h["xi"][-500:, 7:9] - theta).max() < np.deg2rad(1.0)
    assert np.linalg.norm(h["nu"][-1, :3]) < 1e-3   # at rest at the end


def test_rotors_carry_the_weight_in_steady_hover():
    plant = make_plant()
    fly(plant, UamController(P), 4.0)
    thrust = K_T * np.sum(plant.rotor_w ** 2)
    assert thrust == pytest.approx(MASS * G, rel=2e-3)


# ---- arm sweep with and without the inverse-dynamics feed-forward ------------------------

SWEEP_1, SWEEP_2 = np.deg2rad(90.0), np.deg2rad(60.0)


def sweep_targets(t: float) -> tuple[float, float]:
    """Square-wave targets; the trajectory generator turns them into 1 rad/s ramps.
    Half periods exceed the ramp time (2 A / v + v / a) so every leg is completed."""
    a = SWEEP_1 * (1.0 if int(t / 3.5) % 2 == 0 else -1.0)
    b = SWEEP_2 * (1.0 if int(t / 2.5) % 2 == 0 else -1.0)
    return a, b


def test_arm_sweep_feed_forward_keeps_the_base_and_is_needed():
    results = {}
    for ff in (True, False):
        h = fly(make_plant(), UamController(P, base_ff=ff), 14.0, joints=sweep_targets)
        results[ff] = float(np.linalg.norm(h["xi"][:, :3], axis=1).max())
        th, thd = h["xi"][:, 7:9], h["nu"][:, 6:8]
        # the sweep really happened: full amplitude both ways, at the commanded 1 rad/s
        for j, amp in ((0, SWEEP_1), (1, SWEEP_2)):
            assert th[:, j].max() > amp - np.deg2rad(1.0) and th[:, j].min() < -amp + np.deg2rad(1.0)
            assert np.abs(thd[:, j]).max() == pytest.approx(1.0, abs=0.05)
        # and the joints tracked their reference
        assert np.abs(th - h["ref"]).max() < np.deg2rad(1.0)
    assert results[True] < 0.05, results
    assert results[False] >= 2.0 * results[True], results


def test_feed_forward_still_helps_with_a_wrong_model():
    """The plant is 10 % heavier (every body), its inertias 10 % smaller, link 2's
    CoM 1 cm further out and k_t 8 % lower than the controller believes. The sweep
    starts after 6 s, once the integrators carry the extra weight; the horizontal
    base error (the arm's moment tilts the base, which moves it sideways) is still
    at least 2x smaller with the feed-forward."""
    from aerohook.params import Params
    d = P.to_dict()
    for b in d["bodies"]:
        b["mass"] *= 1.1
        b["inertia"] = (np.asarray(b["inertia"], float) * 0.9).tolist()
    d["bodies"][2]["com"] = [0.0, d["bodies"][2]["com"][1] + 0.01, 0.0]
    d["rotors"]["k_t"] *= 0.92
    wrong = Params.from_dict(d)

    def joints(t):
        return sweep_targets(t - 6.0) if t >= 6.0 else (0.0, 0.0)

    xy = {}
    for ff in (True, False):
        xi0 = np.zeros(9)
        xi0[3] = 1.0
        plant = Plant(wrong, PlantConfig(joint_input="current"), xi=xi0, nu=np.zeros(8), rotor_w=trim_speeds())
        h = fly(plant, UamController(P, base_ff=ff), 20.0, joints=joints)
        sweeping = h["t"] >= 6.0
        xy[ff] = float(np.linalg.norm(h["xi"][sweeping, :2], axis=1).max())
    assert xy[True] < 0.05 and xy[False] >= 2.0 * xy[True], xy


def test_feed_forward_is_the_inverse_dynamics_at_the_commanded_accelerations():
    """The feed-forward is the inverse dynamics, checked against Pinocchio at moving
    states: joint torques at the commanded accelerations, the base wrench with the
    joints' measured acceleration; thrust request = its z force, torque = its torque."""
    rng = np.random.default_rng(8)
    model, data = pin_model.build(D)
    for _ in range(20):
        xi = np.zeros(9)
        xi[:3] = rng.normal(size=3)
        xi[3:7] = np.roll(Rotation.from_rotvec(rng.normal(scale=0.2, size=3)).as_quat(), 1)
        xi[7:9] = rng.uniform(-1.5, 1.5, 2)
        nu = rng.normal(scale=0.5, size=8)
        ctl = UamController(P)
        cmd = ctl.step(xi, nu, DT_CTRL, position=rng.normal(size=3), yaw=0.3, joint_targets=(0.5, -0.4))
        # joints: the commanded accelerations; base: the joints as they really move (a
        # fresh controller has seen no rate change yet, so their acceleration is 0)
        want = pin_model.rnea(model, data, xi, nu, cmd.nu_dot_cmd)
        base_acc = np.array(cmd.nu_dot_cmd, dtype=float)
        base_acc[6:] = 0.0
        want_base = pin_model.rnea(model, data, xi, nu, base_acc)
        assert np.allclose(cmd.u_ff[:6], want_base[:6], rtol=1e-9, atol=1e-9)
        assert np.allclose(cmd.u_ff[6:], want[6:], rtol=1e-9, atol=1e-9)
        thrust = np.clip(want_base[2], ctl.config.base.thrust_min, ctl.config.base.thrust_max)
        assert np.allclose(cmd.wrench, [thrust, *want_base[3:6]], atol=1e-9)
        # a second period with the joints accelerating: the base feed-forward follows the
        # filtered difference of the measured joint rates (time constant 20 ms)
        nu2 = nu.copy()
        nu2[6:] += np.array([0.02, -0.01])
        cmd2 = ctl.step(xi, nu2, DT_CTRL, position=rng.normal(size=3), yaw=0.3, joint_targets=(0.5, -0.4))
        acc = np.array(cmd2.nu_dot_cmd, dtype=float)
        acc[6:] = DT_CTRL / (0.020 + DT_CTRL) * (nu2[6:] - nu[6:]) / DT_CTRL
        assert np.allclose(cmd2.u_ff[:6], pin_model.rnea(model, data, xi, nu2, acc)[:6], rtol=1e-9, atol=1e-9)


def test_feed_forward_at_rest_is_the_weight_and_the_arm_moment():
    """Hovering at rest at the setpoint: thrust = m g, and the torque request is the
    moment of the arm's weight about the base CoM, -(r_c x m_arm g_W) in {B}."""
    theta = (0.4, 0.9)
    xi = np.zeros(9)
    xi[3], xi[7:9] = 1.0, theta
    cmd = UamController(P).step(xi, np.zeros(8), DT_CTRL, joint_targets=theta)
    model, data = pin_model.build(D)
    qp, _ = pin_model.to_pin(xi, np.zeros(8))
    import pinocchio as pin
    pin.forwardKinematics(model, data, qp)
    moment = np.zeros(3)
    for k, jid in enumerate((2, 3)):   # joints 1, 2 carry links 1, 2
        b = D["bodies"][k + 1]
        c_W = data.oMi[jid].act(np.asarray(b["com"], float))
        moment += np.cross(c_W, [0.0, 0.0, -b["mass"] * G])
    assert cmd.wrench[0] == pytest.approx(MASS * G, rel=1e-9)
    assert np.allclose(cmd.wrench[1:], -moment, atol=1e-9)


# ---- position steps on the full plant -----------------------------------------------------

@pytest.mark.parametrize("direction", [(1.0, 0.0), (np.sqrt(0.5), -np.sqrt(0.5))])
def test_one_metre_horizontal_step(direction):
    target = np.array([direction[0], direction[1], 0.0])
    h = fly(make_plant(theta=(0.0, 0.5)), UamController(P), 6.0, position=target, joints=lambda t: (0.0, 0.5))
    t, pos = h["t"], h["xi"][:, :3]
    along = pos @ target            # progress along the step direction (target is unit length)
    overshoot = along.max() - 1.0
    outside = np.nonzero(np.linalg.norm(pos - target, axis=1) > 0.05)[0]
    settle = t[outside[-1]] if outside.size else 0.0
    assert overshoot < 0.10, overshoot
    assert settle < 3.0, settle
    assert np.abs(pos[:, 2]).max() < 0.05   # altitude held through the manoeuvre


# ---- saturation and anti-windup -----------------------------------------------------------

def test_thrust_saturation_freezes_the_position_integrator_and_recovers():
    """A 45 N downward push needs more than the rotors' collective thrust limit: the
    vehicle sinks, the thrust is flagged limited, the velocity integrator does not
    move while it is, and after the push the vehicle climbs back without a large
    overshoot."""
    plant, ctl = make_plant(), UamController(P)
    log = {"limited": [], "vint": []}

    def on_step(t, cmd):
        log["limited"].append(cmd.thrust_limited)
        log["vint"].append(ctl.integrators["velocity"][2])
        assert np.all((cmd.throttles >= 0.0) & (cmd.throttles <= 100.0))

    h = fly(plant, ctl, 8.0, f_ext=lambda t: (0.0, 0.0, -45.0) if 1.0 <= t < 1.5 else (0.0, 0.0, 0.0),
            on_step=on_step)
    limited, vint = np.array(log["limited"]), np.array(log["vint"])
    assert limited.sum() > 50                          # saturation was really reached
    frozen = limited[:-1]                              # the flag of step k freezes step k + 1
    assert np.all(np.diff(vint)[frozen] == 0.0)
    z, t = h["xi"][:, 2], h["t"]
    depth = -z.min()
    assert depth > 0.3                                 # the push did win over the rotors
    assert z[t > 1.5].max() < 0.1 * depth              # climbs back, overshoot < 10 % of the fall
    # climbing back is limited to vel_max_z: back within 5 cm once that time (plus
    # ~2 s for the loop to settle) has passed since the push ended
    back = 1.5 + depth / ctl.config.base.vel_max_z + 2.0
    assert back < 8.0 and np.abs(z[t > back]).max() < 0.05


def test_large_yaw_request_gives_way_to_roll_pitch_and_thrust():
    """Yaw has the least rotor authority (k_tau / k_t lever): a 170 deg yaw step
    saturates it, the allocation cuts yaw first and the position is still held."""
    plant, ctl = make_plant(), UamController(P)
    flags = {"yaw": 0, "rp": 0}

    def on_step(t, cmd):
        flags["yaw"] += cmd.yaw_reduced
        flags["rp"] += cmd.roll_pitch_reduced

    target = np.deg2rad(170.0)
    h = fly(plant, ctl, 4.0, yaw=target, on_step=on_step)
    assert flags["yaw"] > 0 and flags["rp"] == 0
    assert np.linalg.norm(h["xi"][:, :3], axis=1).max() < 0.03
    yaw_err = np.abs(wrapped(np.array([yaw_of(q) for q in h["xi"][:, 3:7]]) - target))
    assert yaw_err[h["t"] > 3.0].max() < np.deg2rad(2.0)


def test_roll_pitch_saturation_freezes_the_rate_integrator():
    """Upset recovery from 60 deg of roll while rolling further at 8 rad/s: the
    requested roll torque exceeds what the rotor arms can give at any collective
    thrust, the allocation scales roll/pitch and while it does the rate integrator
    stays put; the vehicle still comes back level."""
    xi, nu = np.zeros(9), np.zeros(8)
    xi[3:7] = np.roll(Rotation.from_euler("x", np.deg2rad(60.0)).as_quat(), 1)
    nu[3] = 8.0
    plant = Plant(P, PlantConfig(joint_input="current"), xi=xi, nu=nu, rotor_w=trim_speeds())
    ctl = UamController(P)
    log = {"rp": [], "rate": []}

    def on_step(t, cmd):
        log["rp"].append(cmd.roll_pitch_reduced)
        log["rate"].append(ctl.integrators["rate"].copy())

    h = fly(plant, ctl, 3.0, on_step=on_step)
    rp, rate = np.array(log["rp"]), np.array(log["rate"])
    assert rp.sum() > 5
    assert np.all(np.diff(rate, axis=0)[rp[:-1]] == 0.0)
    tilt = np.array([np.arccos(np.clip(Rotation.from_quat(np.roll(q, -1)).apply([0, 0, 1.0])[2], -1, 1))
                     for q in h["xi"][:, 3:7]])
    # never rolled over, and after 1 s back inside the tilt the position loop may ask for
    assert tilt.max() < np.pi / 2
    assert tilt[h["t"] > 1.0].max() < ctl.config.base.tilt_max + np.deg2rad(2.0)


def test_current_clamp_freezes_the_joint_integrator():
    """With a 20 mA current limit joint 2 cannot lift link 2 to 80 deg (its weight's
    moment needs more): the current is clamped, the joint integrator does not wind
    up, and the joint stays below the target."""
    plant, ctl = make_plant(), UamController(P)
    ctl.config.arm.current_max[1] = 0.02
    log = {"clamped": [], "integ": []}

    def on_step(t, cmd):
        log["clamped"].append(cmd.current_clamped)
        log["integ"].append(ctl.integrators["joint"][1])
        assert abs(cmd.joint_currents[1]) <= 0.02

    target = np.deg2rad(80.0)
    h = fly(plant, ctl, 3.0, joints=lambda t: (0.0, target), on_step=on_step)
    clamped, integ = np.array(log["clamped"]), np.array(log["integ"])
    assert clamped[-100:].all()
    assert np.all(np.diff(integ)[clamped[:-1]] == 0.0)
    # torque available: k_m i + iota (eq 4.5) vs link 2's moment m2 g r2 sin(theta)
    tau_max = D["servo"]["k_m"] * 0.02 + D["servo"]["iota"]
    b2 = D["bodies"][2]
    assert h["xi"][-1, 8] < target - np.deg2rad(5.0)
    assert tau_max < b2["mass"] * G * b2["com"][1] * np.sin(target)


# ---- arm: trajectory, limits ---------------------------------------------------------------

def test_joint_reference_is_a_trapezoid_with_the_configured_limits():
    """0 -> 1.2 rad at v = 1 rad/s, a = 4 rad/s^2 takes d / v + v / a = 1.45 s."""
    ctl = UamController(P)
    v_max, a_max = ctl.config.arm.vel_max[1], ctl.config.arm.acc_max[1]
    xi = np.zeros(9)
    xi[3] = 1.0
    refs, vels = [], []
    for _ in range(1000):   # the reference does not depend on the measured joint after the start
        cmd = ctl.step(xi, np.zeros(8), DT_CTRL, joint_targets=(0.0, 1.2))
        refs.append(cmd.joint_ref[1])
        vels.append(cmd.joint_ref_vel[1])
    refs, vels = np.array(refs), np.array(vels)
    acc = np.diff(vels) / DT_CTRL
    assert np.abs(vels).max() <= v_max + 1e-12
    assert np.abs(acc).max() <= a_max + 1e-9
    arrive = (np.argmax(refs >= 1.2 - 1e-12) + 1) * DT_CTRL
    assert arrive == pytest.approx(1.2 / v_max + v_max / a_max, abs=3 * DT_CTRL)
    assert refs.max() <= 1.2 + 1e-12 and refs[-1] == 1.2


def test_joint_targets_are_kept_inside_the_limits():
    plant, ctl = make_plant(), UamController(P)
    margin = ctl.config.arm.limit_margin
    seen = []
    h = fly(plant, ctl, 4.0, joints=lambda t: (0.0, 5.0), on_step=lambda t, c: seen.append(c.target_clamped))
    assert all(seen)
    j2_max = D["joints"]["max"][1]
    assert h["ref"][:, 1].max() == pytest.approx(j2_max - margin, abs=1e-12)
    assert h["xi"][:, 8].max() < j2_max - margin + np.deg2rad(1.0)


# ---- bad input ------------------------------------------------------------------------------

@pytest.mark.parametrize("what", ["xi", "nu", "position", "joint_targets", "yaw"])
def test_nan_input_is_rejected_and_changes_nothing(what):
    xi = np.zeros(9)
    xi[3], xi[7:9] = 1.0, (0.2, 0.3)
    nu = np.full(8, 0.1)
    good = UamController(P)
    bad = UamController(P)
    for c in (good, bad):
        c.step(xi, nu, DT_CTRL, position=(0.3, 0.0, 0.0), joint_targets=(0.5, 0.5))
    kw = dict(xi=xi.copy(), nu=nu.copy(), position=np.array([0.3, 0.0, 0.0]), joint_targets=np.array([0.5, 0.5]),
              yaw=0.0)
    if what == "yaw":
        kw["yaw"] = np.nan
    else:
        kw[what][1] = np.nan
    with pytest.raises(CoreError, match="NaN"):
        bad.step(kw.pop("xi"), kw.pop("nu"), DT_CTRL, **kw)
    # the rejected call left no trace: both controllers answer the next call alike
    a = good.step(xi, nu, DT_CTRL, position=(0.3, 0.0, 0.0), joint_targets=(0.5, 0.5))
    b = bad.step(xi, nu, DT_CTRL, position=(0.3, 0.0, 0.0), joint_targets=(0.5, 0.5))
    assert np.array_equal(a.throttles, b.throttles) and np.array_equal(a.joint_currents, b.joint_currents)
    assert all(np.array_equal(good.integrators[k], bad.integrators[k]) for k in good.integrators)


def test_bad_sizes_and_steps_are_rejected():
    ctl = UamController(P)
    xi = np.zeros(9)
    xi[3] = 1.0
    with pytest.raises(ValueError):
        ctl.step(xi[:8], np.zeros(8), DT_CTRL)
    with pytest.raises(CoreError):
        ctl.step(xi, np.zeros(8), 0.0)
    with pytest.raises(CoreError):
        ctl.step(np.zeros(9), np.zeros(8), DT_CTRL)   # zero quaternion
