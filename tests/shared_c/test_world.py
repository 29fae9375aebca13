"""The simulated world (host/aerohook/sim/world.py over shared_c ah_world / ah_contact)
checked against physical laws, with the reference quantities computed HERE:

- at rest on the legs with throttle 0: no drift (< 1 mm in 10 s), no bounce, the
  contact forces carry exactly the weight and each foot sinks by W / (4 k);
- stick-slip friction: a push inside the cone gives a bounded creep-free offset
  F / (4 k_t); a push beyond it slides with a = (F - mu W) / M (Coulomb);
- take-off at thrust above the weight leaves the ground level; landing settles at
  the static sag; dropping on the legs never creates energy, and on frictionless
  ground keeps the horizontal momentum;
- the hook's ground contact takes load when the legs are too short for the arm;
- the hook force input maps into u_B as the transposed hook Jacobian (virtual work
  with a numpy forward kinematics and finite differences);
- the pallet is caught when the hook passes through its loop moving up, not when it
  misses; carried, it raises the hover throttle by sqrt((M + m_p) / M); placing
  releases it and it stays where it was put;
- wind: drag on the air-relative velocity, the 1-cosine gust's shape, and the
  turbulence's standard deviation and correlation (AR(1) theory);
- determinism per seed and refusal of bad input."""
from __future__ import annotations

import copy

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook import dynamics, params
from aerohook.core.ffi import ffi, lib
from aerohook.sim.plant import PlantConfig
from aerohook.sim.world import Wind, World

from helpers.world_setup import (D, DT, G, LG, M, P, PL, W, balanced_throttle, energy, fk_hook,
                                 params_with, pass_through_loop)









# ---------------------------------------------------------------- ground contact
def test_rests_on_the_ground_without_drift_or_bounce():
    w = World(P, seed=3)
    w.place_on_ground(x=0.3, y=-0.2)
    start = w.xi.copy()
    zs, contacts = [], []
    for _ in range(1000):  # 10 s at 1 kHz, sampled every 10 ms
        tr = w.step(DT, [0.0] * 4, n=10)
        zs.append(tr.xi[2])
        contacts.append(tr.foot_contact.all())
    assert all(contacts), "a foot left the ground: the vehicle bounced"
    drift = np.linalg.norm(w.xi[:2] - start[:2])
    assert drift < 1e-3 and drift < 1e-9  # exactly symmetric loading: no creep at all
    sag = W / (4.0 * LG["stiffness"])  # static spring deflection per foot
    assert w.xi[2] == pytest.approx(start[2] - sag, abs=1e-7)
    # no bounce: the height never overshoots the static sag by more than 10 %
    assert min(zs) > start[2] - 1.1 * sag and max(zs) <= start[2]
    assert np.allclose(tr.contact_force_W, [0.0, 0.0, W], rtol=1e-9, atol=1e-9)
    assert np.allclose(tr.specific_force_B, [0.0, 0.0, G], atol=1e-9)  # the IMU reads +g on z_B
    assert np.allclose(tr.nu, 0.0, atol=1e-9)
    assert not tr.hook_contact  # the hanging hook clears the ground


def test_stick_inside_the_friction_cone_slide_outside():
    # horizontal push applied at the feet's height (no tipping moment)
    def push(fx: float, seconds: float):
        w = World(P, seed=1)
        w.place_on_ground()
        w.step(DT, [0.0] * 4, n=500)  # settle
        z_feet = float(np.min(w.feet_B[:, 2]))
        f = np.array([fx, 0.0, 0.0])
        tau = np.cross([0.0, 0.0, z_feet], f)
        x0 = w.xi[0]
        com0 = system_com(w)
        trace = []
        for _ in range(int(seconds / 0.01)):
            w.step(DT, [0.0] * 4, n=10, f_ext_W=f, tau_ext_W=tau)
            trace.append(w.xi[0] - x0)
        return w, np.array(trace), system_com(w) - com0

    mu = LG["mu"]
    f_in = 0.5 * mu * W
    w, trace, _ = push(f_in, 3.0)
    expected = f_in / (4.0 * LG["tangent_stiffness"])  # four sticking springs in parallel
    assert trace[-1] == pytest.approx(expected, rel=1e-3)
    assert abs(trace[-1] - trace[-100]) < 1e-7  # no creep under a constant push
    f_out = 1.5 * mu * W
    seconds = 1.0
    w, trace, dcom = push(f_out, seconds)
    a = (f_out - mu * W) / M  # Coulomb: the ground's friction is mu N, N = W
    # x_G = a t^2 / 2, less the elastic offset built up before slip (mu W / (4 k_t))
    assert dcom[0] == pytest.approx(0.5 * a * seconds ** 2, rel=0.03)


def system_com(w: World) -> np.ndarray:
    k = dynamics.kinematics(P, w.xi)
    masses = np.array([b["mass"] for b in P["bodies"]])
    return masses @ k["com_W"] / masses.sum()


def test_take_off_and_landing():
    w = World(P, seed=2)
    w.place_on_ground()
    w.step(DT, [0.0] * 4, n=300)
    z_rest = w.xi[2]
    u_up = balanced_throttle(1.3 * W)
    lifted_at = None
    for k in range(150):  # 1.5 s
        tr = w.step(DT, u_up, n=10)
        if lifted_at is None and not tr.foot_contact.any():
            lifted_at = k
        if lifted_at is not None:
            assert not tr.foot_contact.any(), "touched the ground again after take-off"
    assert lifted_at is not None and w.xi[2] > z_rest + 0.5
    tilt = Rotation.from_quat(np.roll(w.xi[3:7], -1)).magnitude()
    assert tilt < 1e-3  # straight up, no kick from the ground
    # climbing at 0.3 g, less the drag of eq 7.1, once the rotors have spun up
    a_expected = (1.3 * W - D["drag"]["linear"][2] * tr.nu[2]) / M - G
    assert tr.nu_dot[2] == pytest.approx(a_expected, rel=1e-3)
    # land: hover thrust minus 10 %, then cut the throttle after touchdown
    w.set_state(w.xi, np.zeros(8), w.rotor_w)
    u_down = balanced_throttle(0.9 * W)
    for _ in range(3000):
        tr = w.step(DT, u_down, n=10)
        if tr.foot_contact.any():
            break
    assert tr.foot_contact.any(), "never touched down"
    for _ in range(300):
        tr = w.step(DT, [0.0] * 4, n=10)
    assert tr.foot_contact.all()
    assert np.linalg.norm(tr.nu) < 1e-6
    assert w.xi[2] == pytest.approx(z_rest, abs=1e-4)
    assert np.allclose(tr.contact_force_W[2], W, rtol=1e-6)


def test_drop_dissipates_energy_and_frictionless_ground_keeps_momentum():
    cfg = PlantConfig.rigid(rotor_forces=False)  # no drag, no joint friction: only the contact dissipates
    w = World(P, cfg, seed=0)
    z0 = 0.05 - float(np.min(w.feet_B[:, 2]))
    w.set_state([0, 0, z0, 1, 0, 0, 0, 0, 0])
    e0 = energy(w)
    es = [e0]
    for _ in range(400):
        w.step(DT, [0.0] * 4, n=2)
        es.append(energy(w))
    es = np.array(es)
    assert np.all(np.diff(es) < 1e-6), "the contact created energy"
    assert es[-1] < e0 - 0.5 * M * G * 0.05 * 0.5  # most of the drop's energy is gone
    # frictionless ground: horizontal momentum of the whole system is conserved
    p = params_with(landing_gear=dict(mu=0.0, tangent_stiffness=0.0, tangent_damping=0.0, hook_mu=0.0,
                                      hook_tangent_stiffness=0.0, hook_tangent_damping=0.0))
    w = World(p, cfg, seed=0)
    w.set_state([0, 0, z0, 1, 0, 0, 0, 0, 0], [0.4, -0.2, 0, 0, 0, 0, 0, 0])
    masses = np.array([b["mass"] for b in p["bodies"]])

    def momentum() -> np.ndarray:
        J = dynamics.kinematics(p, w.xi)["J_nu"]
        v = (J[:9] @ w.nu).reshape(3, 3)
        return masses @ v

    m0 = momentum()
    touched = False
    for _ in range(300):
        tr = w.step(DT, [0.0] * 4, n=2)
        touched |= bool(tr.foot_contact.any())
    assert touched
    assert np.allclose(momentum()[:2], m0[:2], atol=1e-9)


def test_hook_touches_the_ground_when_the_legs_are_short():
    short = [[x, y, -0.25] for x, y, _ in LG["feet"]]  # hook hangs 0.305 m below the CoM
    p = params_with(landing_gear=dict(feet=short))
    w = World(p, seed=0)
    w.place_on_ground(theta=(0.0, 0.5))  # the hook, lowest, touches first; the free arm folds up
    for _ in range(300):
        tr = w.step(DT, [0.0] * 4, n=10)
    assert tr.hook_contact and tr.hook_force_W[2] > 0.05 and tr.foot_contact.all()
    assert tr.xi[8] > 0.55  # the ground pushed the hook (and the arm) up
    assert np.allclose(tr.contact_force_W, [0.0, 0.0, W], rtol=1e-6, atol=1e-6)  # feet + hook carry the weight
    assert tr.hook_W[2] > -0.002 and np.linalg.norm(tr.nu) < 1e-6  # at rest, not sinking through the floor




def test_hook_force_maps_through_the_hook_jacobian():
    xi = np.array([0.1, -0.2, 1.0, *Rotation.from_euler("xyz", [0.2, -0.3, 0.5]).as_quat()[[3, 0, 1, 2]], 0.7, -0.9])
    f = np.array([0.3, -1.2, 2.5])
    # Q_i = f . d p_hook / d nu_i by central differences on the configuration manifold
    eps = 1e-6
    Q = np.zeros(8)
    for i in range(8):
        xp, xm = xi.copy(), xi.copy()
        if i < 3:
            xp[i] += eps
            xm[i] -= eps
        elif i < 6:
            dq = np.zeros(3)
            dq[i - 3] = eps
            for x, s in ((xp, 1.0), (xm, -1.0)):
                r = Rotation.from_quat(np.roll(xi[3:7], -1)) * Rotation.from_rotvec(s * dq)  # body-frame turn
                x[3:7] = np.roll(r.as_quat(), 1)
        else:
            xp[i + 1] += eps
            xm[i + 1] -= eps
        Q[i] = f @ (fk_hook(xp) - fk_hook(xm)) / (2 * eps)
    R = Rotation.from_quat(np.roll(xi[3:7], -1)).as_matrix()
    expected = np.concatenate([R.T @ Q[:3], Q[3:]])

    p = P.to_c()
    m = ffi.new("ah_dyn_model_t *")
    assert lib.ah_dyn_model_from_vehicle(p, m) == 0
    cfg = ffi.new("ah_plant_config_t *")
    lib.ah_plant_config_default(cfg)
    cfg.hook_force = 1
    s = ffi.new("ah_plant_state_t *")
    lib.ah_plant_state_init(s, [0, 0, 0], [0, 0], 0.0)
    for i in range(9):
        s.xi[i] = xi[i]
    inp = ffi.new("ah_plant_input_t *")
    ev0, ev1 = ffi.new("ah_plant_eval_t *"), ffi.new("ah_plant_eval_t *")
    assert lib.ah_plant_eval(p, m, cfg, inp, s, ev0) == 0
    for i in range(3):
        inp.f_hook_W[i] = f[i]
    assert lib.ah_plant_eval(p, m, cfg, inp, s, ev1) == 0
    assert np.allclose(np.array(list(ev1.u_B)) - np.array(list(ev0.u_B)), expected, atol=1e-8)
    cfg.hook_force = 0  # off (the default): the field is ignored
    assert lib.ah_plant_eval(p, m, cfg, inp, s, ev1) == 0
    assert list(ev1.u_B) == list(ev0.u_B)


# ---------------------------------------------------------------- pallet


def test_pallet_caught_through_the_loop_not_when_missing():
    w, tr, events = pass_through_loop(0.0)
    assert [e[0] for e in events] == ["caught"] and tr.pallet_carried
    hook_at_catch = events[0][1]
    assert abs(hook_at_catch[0]) < 0.5 * PL["loop_width"] and abs(hook_at_catch[1]) < 0.5 * PL["loop_depth"]
    assert PL["size"][2] < hook_at_catch[2] < PL["size"][2] + PL["loop_height"]
    # carried: it hangs at the hook with the offset it had at the catch, lifted off the ground
    assert tr.pallet_pos_W[2] > 0.0 and np.allclose(tr.pallet_vel_W, tr.hook_vel_W)
    assert np.allclose(tr.pallet_pos_W, tr.hook_W + (np.r_[0.0, 0.0, 0.0] - hook_at_catch), atol=1e-12)
    # missing the loop sideways (beyond its half span) catches nothing
    w, tr, events = pass_through_loop(0.5 * PL["loop_width"] + 0.01)
    assert events == [] and not tr.pallet_carried and np.allclose(tr.pallet_pos_W[:2], [0.07, 0.0])


def test_carried_pallet_raises_hover_throttle_by_sqrt_mass_ratio():
    w, _, _ = pass_through_loop(0.0)
    assert w.pallet_carried
    mp = w.pallet_mass
    u0 = balanced_throttle(W)  # hover of the bare vehicle
    k_r = D["rotors"]["k_r"]

    def vertical_acc(scale: float) -> float:
        u = scale * u0
        w.set_state([0, 0, 2.0, 1, 0, 0, 0, 0, 0], np.zeros(8), k_r * u)
        return float(w.truth(u).nu_dot[2])

    # thrust ~ u^2: the vertical acceleration is affine in scale^2; solve for zero
    a1, a2 = vertical_acc(1.0), vertical_acc(1.1)
    s2 = 1.0 - a1 * (1.1 ** 2 - 1.0) / (a2 - a1)
    assert np.sqrt(s2) == pytest.approx(np.sqrt((M + mp) / M), rel=1e-9)
    assert a1 == pytest.approx(-G * mp / (M + mp), rel=1e-9)
    # and in a simulation: the scaled throttle holds height, the bare one sinks
    u = np.sqrt(s2) * u0
    w.set_state([0, 0, 2.0, 1, 0, 0, 0, 0, 0], np.zeros(8), k_r * u)
    tr = w.step(DT, u, n=1000)
    assert abs(tr.xi[2] - 2.0) < 1e-4 and tr.pallet_carried
    w.set_state([0, 0, 2.0, 1, 0, 0, 0, 0, 0], np.zeros(8), k_r * u0)
    tr = w.step(DT, u0, n=1000, f_ext_W=[0, 0, 0])
    assert tr.xi[2] - 2.0 == pytest.approx(-0.5 * G * mp / (M + mp), rel=0.05)


def test_placing_releases_the_pallet_and_it_stays():
    w, tr, _ = pass_through_loop(0.0)
    assert w.pallet_carried
    mp = w.pallet_mass
    # carry it 0.3 m along x and lower it at 5 cm/s
    w.set_state(w.xi + np.r_[0.3, 0, 0, 0, 0, 0, 0, 0, 0], [0, 0, -0.05, 0, 0, 0, 0, 0])
    events = []
    for _ in range(400):
        lift = (M + (mp if w.pallet_carried else 0.0)) * G
        tr = w.step(DT, [0.0] * 4, n=10, f_ext_W=[0, 0, lift])
        if tr.pallet_event != "none":
            events.append((tr.pallet_event, tr.pallet_pos_W.copy(), tr.hook_W.copy()))
        if not w.pallet_carried:
            break
    assert [e[0] for e in events] == ["released"]
    placed = events[0][1]
    assert placed[2] == 0.0 and placed[0] == pytest.approx(0.3, abs=0.01)
    # the hook moves down and out of the loop sideways, then the vehicle climbs away
    w.set_state(w.xi, [0, 0.3, -0.02, 0, 0, 0, 0, 0])
    w.step(DT, [0.0] * 4, n=500, f_ext_W=[0, 0, M * G])
    w.set_state(w.xi, [0, 0, 0.3, 0, 0, 0, 0, 0])
    tr = w.step(DT, [0.0] * 4, n=1000, f_ext_W=[0, 0, M * G])
    assert not tr.pallet_carried and w.n_catches == 1 and w.n_releases == 1
    assert np.array_equal(tr.pallet_pos_W, placed)
    assert np.allclose(tr.pallet_force_W, 0.0)


def hook_under_the_bar(attachment: str = "pendulum"):
    """The hook enters the loop sideways at 0.2 m/s, stops under the bar, then rises
    at 0.1 m/s (rotors off, drag off; an external lift holds the vehicle's weight)."""
    w = World(P, PlantConfig(drag=False), seed=1, pallet_attachment=attachment)
    w.set_pallet([0.0, 0.0, 0.0])
    z_hook = PL["size"][2] + 0.3 * PL["loop_height"]
    z_base = z_hook - fk_hook(np.array([0, 0, 0, 1.0, 0, 0, 0, 0, 0]))[2]
    w.set_state([0, -0.1, z_base, 1, 0, 0, 0, 0, 0], [0, 0.2, 0.0, 0, 0, 0, 0, 0])
    tr = w.step(DT, [0.0] * 4, n=500, f_ext_W=[0, 0, W])
    assert not tr.pallet_carried and abs(tr.hook_W[1]) < 1e-9
    w.set_state(w.xi, [0, 0, 0.1, 0, 0, 0, 0, 0])
    return w


def system_momentum(w: World, tr) -> np.ndarray:
    J = dynamics.kinematics(P, w.xi)["J_nu"]
    masses = np.array([b["mass"] for b in P["bodies"]])
    return masses @ (J[:9] @ w.nu).reshape(3, 3) + w.pallet_mass * tr.pallet_vel_W


def test_pendulum_pallet_hangs_on_the_rope_and_conserves_momentum():
    w = hook_under_the_bar("pendulum")
    mp = w.pallet_mass
    events = []
    for _ in range(600):
        tr = w.step(DT, [0.0] * 4, n=1, f_ext_W=[0, 0, (M + (mp if w.pallet_carried else 0.0)) * G])
        if tr.pallet_event != "none":
            events.append(tr.pallet_event)
    assert events == ["caught"] and tr.pallet_carried and tr.rope_taut
    # lifted off the ground: the pallet hangs below the hook on the rope (bar on the hook)
    assert not np.any(tr.pallet_force_W) and tr.pallet_pos_W[2] > 0.02
    rope = tr.hook_W - (tr.pallet_pos_W + [0, 0, 0.5 * PL["size"][2]])
    assert np.linalg.norm(rope) == pytest.approx(0.5 * PL["size"][2] + PL["loop_height"], rel=0.05)
    # a sideways push starts a swing; afterwards the external forces cancel: the momentum
    # of vehicle + pallet stays put while the rope, arm and vehicle trade it among them
    tr = w.step(DT, [0.0] * 4, n=200, f_ext_W=[0.5, 0, (M + mp) * G])
    p0 = system_momentum(w, tr)
    swing, tension = [], []
    for _ in range(1000):
        tr = w.step(DT, [0.0] * 4, n=1, f_ext_W=[0, 0, (M + mp) * G])
        swing.append(tr.pallet_pos_W[0] - tr.hook_W[0])
        tension.append(tr.rope_force_W[2])
    assert np.allclose(system_momentum(w, tr), p0, atol=1e-9)
    assert np.ptp(swing) > 2e-3  # it swings relative to the hook
    assert np.mean(tension) == pytest.approx(mp * G, rel=0.02)  # on average the rope carries its weight


def test_pendulum_pallet_placed_when_set_down_and_the_hook_leaves():
    w = hook_under_the_bar("pendulum")
    mp = w.pallet_mass
    tr = w.step(DT, [0.0] * 4, n=800, f_ext_W=[0, 0, (M + mp) * G])  # caught and lifted
    assert tr.pallet_carried and tr.pallet_pos_W[2] > 0.02
    # lower it at 10 cm/s (the lift also balances the rope's pull) until it sits and
    # the rope goes slack: still on the hook
    w.set_state(w.xi, [0, 0, -0.1, 0, 0, 0, 0, 0])
    for _ in range(4000):
        tr = w.step(DT, [0.0] * 4, f_ext_W=[0, 0, M * G + tr.rope_force_W[2]])
        if not tr.rope_taut and np.any(tr.pallet_force_W):
            break
    assert tr.pallet_carried and not tr.rope_taut and tr.pallet_force_W[2] > 0
    tr = w.step(DT, [0.0] * 4, n=300, f_ext_W=[0, 0, M * G])
    assert tr.pallet_carried  # the hook is still inside the loop
    # the hook slides out of the loop sideways: placed; then the vehicle leaves
    w.set_state(w.xi, [0, 0.3, 0.0, 0, 0, 0, 0, 0])
    tr = w.step(DT, [0.0] * 4, n=300, f_ext_W=[0, 0, M * G])
    assert not tr.pallet_carried and w.n_releases == 1
    placed = tr.pallet_pos_W.copy()
    assert placed[2] == 0.0 and np.linalg.norm(placed[:2]) < 0.01
    w.set_state(w.xi, [0, 0, 0.3, 0, 0, 0, 0, 0])
    tr = w.step(DT, [0.0] * 4, n=1000, f_ext_W=[0, 0, M * G])
    assert not tr.pallet_carried and w.n_catches == 1
    assert np.array_equal(tr.pallet_pos_W, placed)


# ---------------------------------------------------------------- wind
def test_wind_drag_gust_and_turbulence_statistics():
    A = np.asarray(D["drag"]["linear"])
    mean = np.array([2.0, -1.0, 0.0])
    w = World(P, PlantConfig(rotor_forces=False), Wind(mean_W=tuple(mean)), seed=0, pallet=False)
    w.set_state([0, 0, 5.0, 1, 0, 0, 0, 0, 0])
    tr = w.step(DT, [0.0] * 4, f_ext_W=[0, 0, W])
    assert np.allclose(tr.wind_force_W, A * mean, rtol=1e-12)  # eq 7.1 on v_W - w_W at v_W ~ 0
    T = 4.0
    tr = w.step(DT, [0.0] * 4, n=int(T / DT), f_ext_W=[0, 0, W])
    # the vehicle drifts towards the wind speed: v = w (1 - exp(-A t / M)) along x, y
    assert np.allclose(tr.nu[:2], mean[:2] * (1 - np.exp(-A[:2] * (T + DT) / M)), rtol=0.03)

    gust = Wind(gust_amp_W=(0.0, 3.0, 0.0), gust_start=0.2, gust_duration=0.5)
    w = World(P, PlantConfig(rotor_forces=False), gust, seed=0, pallet=False)
    w.set_state([0, 0, 5.0, 1, 0, 0, 0, 0, 0])
    for _ in range(100):
        tr = w.step(DT, [0.0] * 4, n=10, f_ext_W=[0, 0, W])
        t = tr.t
        g = 1.5 * (1 - np.cos(2 * np.pi * (t - 0.2) / 0.5)) if 0.2 <= t <= 0.7 else 0.0
        assert tr.wind_W[1] == pytest.approx(g, abs=1e-9)

    sigma, L, V = np.array([0.8, 0.5, 0.3]), np.array([0.05, 0.1, 0.02]), 1.0
    turb = Wind(turb_sigma=tuple(sigma), turb_length=tuple(L), turb_airspeed_min=V)
    w = World(P, PlantConfig(rotor_forces=False), turb, seed=11, pallet=False)
    w.set_state([0, 0, 50.0, 1, 0, 0, 0, 0, 0])
    n = 20000
    u = np.empty((n, 3))
    for k in range(n):
        u[k] = w.step(DT, [0.0] * 4, f_ext_W=[0, 0, W]).wind_W
    u = u[2000:]
    assert np.allclose(u.std(axis=0), sigma, rtol=0.1)
    lag1 = np.array([np.corrcoef(u[:-1, i], u[1:, i])[0, 1] for i in range(3)])
    assert np.allclose(lag1, np.exp(-V * DT / L), atol=0.01)


# ---------------------------------------------------------------- determinism, bad input
def gusty_flight(seed: int) -> np.ndarray:
    wind = Wind(mean_W=(1.0, 0.5, 0.0), turb_sigma=(0.5, 0.5, 0.2))
    w = World(P, wind=wind, seed=seed)
    w.place_on_ground()
    u = balanced_throttle(1.05 * W)
    out = []
    for _ in range(100):
        tr = w.step(DT, u, n=10)
        out.append(np.concatenate([tr.xi, tr.nu, tr.wind_W, tr.specific_force_B]))
    return np.array(out)


def test_same_seed_bit_identical_different_seed_differs():
    a, b, c = gusty_flight(7), gusty_flight(7), gusty_flight(8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c) and np.abs(a - c).max() > 1e-6


def test_bad_input_rejected_and_state_kept():
    w = World(P, seed=0)
    w.place_on_ground()
    w.step(DT, [0.0] * 4, n=10)
    before = (w.xi, w.nu, w.rotor_w, w.t)
    bad_calls = [dict(dt=DT, throttle=[np.nan, 0, 0, 0]), dict(dt=DT, throttle=[101, 0, 0, 0]),
                 dict(dt=DT, throttle=[-1, 0, 0, 0]), dict(dt=0.0, throttle=[0] * 4),
                 dict(dt=np.nan, throttle=[0] * 4), dict(dt=DT, throttle=[0] * 3),
                 dict(dt=DT, throttle=[0] * 4, joint_cmd=[0, np.inf]),
                 dict(dt=DT, throttle=[0] * 4, f_ext_W=[0, np.nan, 0]), dict(dt=DT, throttle=[0] * 4, n=0)]
    for kw in bad_calls:
        with pytest.raises(ValueError):
            w.step(**kw)
    after = (w.xi, w.nu, w.rotor_w, w.t)
    for x, y in zip(before, after):
        assert np.array_equal(x, y)
    with pytest.raises(ValueError):
        w.set_pallet([np.nan, 0, 0])
    with pytest.raises(ValueError):
        w.set_state([0, 0, 1, 0, 0, 0, 0, 0, 0])  # zero quaternion
    with pytest.raises(ValueError):
        World(params_with(landing_gear=dict(stiffness=-1.0)))
    with pytest.raises(ValueError):
        World(params_with(pallet=dict(mass=0.0)))
    with pytest.raises(ValueError):
        World(P, wind=Wind(turb_sigma=(np.nan, 0, 0)))
    with pytest.raises(ValueError):
        World(P, seed=-1)
    with pytest.raises(ValueError):
        World(P, pallet_attachment="glue")
    with pytest.raises(ValueError):
        World(params_with(pallet=dict(rope_stiffness=0.0)))
    d = copy.deepcopy(D)
    del d["landing_gear"]
    with pytest.raises(ValueError):
        World(params.Params.from_dict(d))
    d = copy.deepcopy(D)
    del d["pallet"]
    with pytest.raises(ValueError):
        World(params.Params.from_dict(d))
    World(params.Params.from_dict(d), pallet=False)  # no [pallet] section needed without a pallet


# ---------------------------------------------------------------- the resting pallet as an obstacle
