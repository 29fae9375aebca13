"""The plant integrator (ah_plant_step) against physical laws, with every
mechanical quantity recomputed HERE from the bodies' kinematics (numpy forward
kinematics of the modified-DH chain, scipy rotations), not from the C core:

- no gravity, no rotors: total linear and angular momentum of the three bodies are
  conserved to 1e-9 over 10 s of RK4 at 1 kHz while internal joint torques drive
  the arm;
- gravity, no drag or friction: total energy drifts < 1e-6 relative over 10 s;
- hover at 51 % with the arm hanging: |vertical acceleration| < 0.05 m/s^2;
- RK4 is fourth order, the semi-implicit option first order and both keep |q| = 1;
- bad input is refused and leaves the state untouched."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook import params
from aerohook.sim.plant import Plant, PlantConfig

P = params.default()


def zero_gravity(plant: Plant) -> None:
    """Switch gravity off in the plant's C parameter struct and rebuild its model.

    (ah_vehicle_check, run by Params.to_c, refuses gravity <= 0 for a real vehicle,
    so the copy with gravity 0 is made on the checked struct.)"""
    from aerohook.core.ffi import check, lib

    plant._p.gravity = 0.0
    check(lib.ah_dyn_model_from_vehicle(plant._p, plant._m), "ah_dyn_model_from_vehicle")


def dh(row: dict, theta: float) -> np.ndarray:
    """Modified DH (eq 3.31): Rot_x(alpha) Trans_x(a) Rot_z(theta) Trans_z(d)."""
    ca, sa, ct, st = np.cos(row["alpha"]), np.sin(row["alpha"]), np.cos(theta), np.sin(theta)
    return np.array([[ct, -st, 0, row["a"]],
                     [st * ca, ct * ca, -sa, -sa * row["d"]],
                     [st * sa, ct * sa, ca, ca * row["d"]],
                     [0, 0, 0, 1.0]])


def bodies(d: dict, xi: np.ndarray, nu: np.ndarray):
    """Per body: mass, CoM c_W, CoM velocity, R_W, angular velocity in {W}, inertia in own frame."""
    q = xi[3:7] / np.linalg.norm(xi[3:7])
    t = np.eye(4)
    t[:3, :3] = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
    t[:3, 3] = xi[:3]
    w = t[:3, :3] @ nu[3:6]
    v_o = nu[:3].copy()
    out = []
    for k, b in enumerate(d["bodies"]):
        if k > 0:
            t_new = t @ dh(d["dh"][k - 1], xi[6 + k] + d["dh"][k - 1]["theta_offset"])
            v_o = v_o + np.cross(w, t_new[:3, 3] - t[:3, 3])  # joint origin moves with the parent
            t = t_new
            w = w + nu[5 + k] * t[:3, 2]                       # joint k turns about z of {Lk}
        c = t[:3, 3] + t[:3, :3] @ np.asarray(b["com"])
        v_c = v_o + np.cross(w, c - t[:3, 3])
        out.append((b["mass"], c, v_c, t[:3, :3].copy(), w.copy(), np.asarray(b["inertia"], float)))
    return out


def momentum(d, xi, nu):
    p, l = np.zeros(3), np.zeros(3)
    for m, c, v, r, w, i in bodies(d, xi, nu):
        p += m * v
        l += m * np.cross(c, v) + r @ i @ r.T @ w
    return p, l


def energy(d, xi, nu, f_up: float = 0.0):
    """Kinetic + gravitational energy, minus the work potential of a constant upward force on the base CoM."""
    ke = pe = 0.0
    for m, c, v, r, w, i in bodies(d, xi, nu):
        ke += 0.5 * m * v @ v + 0.5 * w @ (r @ i @ r.T) @ w
        pe += m * d["gravity"] * c[2]
    return ke, pe - f_up * xi[2]


XI0 = np.array([0.3, -0.2, 1.0, *Rotation.from_rotvec([0.2, -0.4, 0.3]).as_quat()[[3, 0, 1, 2]], 0.4, 1.1])
NU0 = np.array([0.2, -0.1, 0.3, 0.5, -0.8, 1.2, 2.0, -3.0])


def test_momentum_conserved_free_floating_with_internal_joint_torques():
    d = P.to_dict()
    d["gravity"] = 0.0
    # Joint friction is internal too (equal and opposite on the two bodies), so it stays
    # on: without it the driven arm pumps joint 1 up to hundreds of rad/s whenever link 2
    # passes the joint-1 axis (inertia about it ~2.6e-5 kg m^2), time scales below 1 ms.
    # Only rotors, drag and gravity are off.
    cfg = PlantConfig(rotor_forces=False, drag=False, joint_limits=False)
    plant = Plant(P, cfg, xi=XI0, nu=NU0)
    zero_gravity(plant)
    p0, l0 = momentum(d, plant.xi, plant.nu)
    assert np.linalg.norm(p0) > 0.1 and np.linalg.norm(l0) > 0.01  # not a trivial zero
    dp = dl = 0.0
    for k in range(10000):
        t = k * 1e-3
        plant.step([0.0] * 4, joint_cmd=[0.01 * np.sin(3.0 * t), 0.05 * np.cos(2.0 * t)], dt=1e-3)
        if k % 100 == 99:
            p, l = momentum(d, plant.xi, plant.nu)
            dp, dl = max(dp, np.max(np.abs(p - p0))), max(dl, np.max(np.abs(l - l0)))
    assert plant.t == pytest.approx(10.0)
    assert np.ptp(plant.xi[7:9]) > 0 and abs(plant.nu[6] - NU0[6]) > 0.1  # the arm was driven
    assert dp < 1e-9, dp
    assert dl < 1e-9, dl


def test_energy_conserved_with_gravity_no_drag_no_friction():
    d = P.to_dict()
    weight = P.total_mass * d["gravity"]
    # a constant world-frame force on the base CoM (the f_ext_W input) keeps the vehicle
    # aloft and is conservative (potential -F z), so the arm swings under gravity for 10 s
    plant = Plant(P, PlantConfig.rigid(rotor_forces=False), xi=XI0, nu=NU0)
    ke0, pe0 = energy(d, plant.xi, plant.nu, weight)
    e0, ke_max, drift = ke0 + pe0, ke0, 0.0
    for _ in range(100):
        plant.step([0.0] * 4, dt=1e-3, n=100, f_ext_W=[0.0, 0.0, weight])
        ke, pe = energy(d, plant.xi, plant.nu, weight)
        ke_max = max(ke_max, ke)
        drift = max(drift, abs(ke + pe - e0))
    assert plant.t == pytest.approx(10.0)
    # relative to the energy that sloshes between kinetic and potential (stricter than |E|)
    assert drift / ke_max < 1e-6, drift / ke_max


def test_hover_at_51_percent_arm_hanging():
    w = 51.0 * P["rotors"]["k_r"]
    plant = Plant(P, PlantConfig(), xi=[0, 0, 0.5, 1, 0, 0, 0, 0, 0], rotor_w=w)
    a_z = plant.evaluate([51.0] * 4)["nu_dot"][2]
    assert abs(a_z) < 0.05, a_z
    # the thesis's printed k_t (a fit in kgf) cannot hold the vehicle up: the check bites
    d = P.to_dict()
    d["rotors"]["k_t"] = 1.095e-6
    bad = Plant(params.Params.from_dict(d), PlantConfig(), xi=[0, 0, 0.5, 1, 0, 0, 0, 0, 0], rotor_w=w)
    assert bad.evaluate([51.0] * 4)["nu_dot"][2] < -5.0


def run_free(dt: float, integrator: str, t_end: float = 0.4) -> np.ndarray:
    plant = Plant(P, PlantConfig.rigid(integrator=integrator), xi=XI0, nu=NU0, rotor_w=0.0)
    plant.step([55.0, 50.0, 52.0, 49.0], joint_cmd=[0.02, -0.03], dt=dt, n=int(round(t_end / dt)))
    return np.concatenate([plant.xi, plant.nu])


def test_rk4_is_fourth_order_and_semi_implicit_first_order():
    ref = run_free(1.25e-4, "rk4")
    e_rk = [np.max(np.abs(run_free(h, "rk4") - ref)) for h in (4e-3, 2e-3)]
    assert 12.0 < e_rk[0] / e_rk[1] < 20.0, e_rk            # 2^4 = 16
    e_si = [np.max(np.abs(run_free(h, "semi_implicit") - ref)) for h in (5e-4, 2.5e-4)]
    assert 1.6 < e_si[0] / e_si[1] < 2.6, e_si               # 2^1
    assert e_rk[1] < e_si[1] / 100


def test_quaternion_stays_unit_over_long_rotation():
    for integ in ("rk4", "semi_implicit"):
        plant = Plant(P, PlantConfig.rigid(integrator=integ, rotor_forces=False), xi=XI0,
                      nu=[0, 0, 0, 3.0, -2.0, 5.0, 0, 0])
        plant.step([0.0] * 4, dt=1e-3, n=3000)
        assert abs(np.linalg.norm(plant.xi[3:7]) - 1.0) < 1e-14


def test_bad_input_is_refused_and_loses_nothing():
    from aerohook.core.ffi import CoreError

    plant = Plant(P, PlantConfig(), xi=XI0, nu=NU0, rotor_w=600.0)
    before = (plant.xi, plant.nu, plant.rotor_w, plant.t)
    for kw in (dict(throttle=[50, 50, np.nan, 50]), dict(throttle=[50, 50, 101, 50]),
               dict(throttle=[50] * 4, joint_cmd=[np.inf, 0]), dict(throttle=[50] * 4, dt=0.0),
               dict(throttle=[50] * 4, dt=-1e-3), dict(throttle=[50] * 4, f_ext_W=[0, np.nan, 0]),
               dict(throttle=[50] * 3)):
        with pytest.raises(ValueError):
            plant.step(**kw)
    after = (plant.xi, plant.nu, plant.rotor_w, plant.t)
    for a, b in zip(before, after):
        assert np.array_equal(a, b)
    # the C core refuses on its own as well (a caller that skips the Python checks)
    from aerohook.core.ffi import lib

    plant._in.throttle[0] = 150.0
    assert lib.ah_plant_step(plant._p, plant._m, plant._cfg, plant._in, 1e-3, plant._s) == lib.AH_ERR_RANGE
    assert np.array_equal(plant.xi, before[0])
    # a state that blows up is refused too, without being written
    plant.set_state(XI0, NU0 * 1e200, 600.0)
    plant._in.throttle[0] = 50.0
    with pytest.raises(CoreError):
        plant.step([50.0] * 4)
    assert np.array_equal(plant.nu, NU0 * 1e200)
    with pytest.raises(CoreError):
        plant.step([50.0] * 4, n=10)  # the n-step loop rolls back as a whole
    assert np.array_equal(plant.nu, NU0 * 1e200) and plant.t == before[3]
    with pytest.raises(ValueError):
        plant.set_state(XI0, [np.nan] * 8, 0.0)


def test_reference_momentum_matches_pinocchio_centroidal_momentum():
    # the numpy kinematics above are the reference of the conservation tests; check them
    # once against pinocchio's centroidal momentum (h about the CoM, world axes)
    import pinocchio as pin
    from helpers import pin_model

    d = P.to_dict()
    model, data = pin_model.build(d)
    rng = np.random.default_rng(11)
    for _ in range(5):
        xi = np.concatenate([rng.normal(size=3), Rotation.random(random_state=rng).as_quat()[[3, 0, 1, 2]],
                             rng.uniform(-2, 2, 2)])
        nu = rng.normal(size=8)
        qp, v = pin_model.to_pin(xi, nu)
        hg = pin.computeCentroidalMomentum(model, data, qp, v)
        c = data.com[0]
        p, l = momentum(d, xi, nu)
        assert np.allclose(p, hg.linear, atol=1e-12)
        assert np.allclose(l, hg.angular + np.cross(c, hg.linear), atol=1e-12)


def test_functional_step_matches_the_plant_object():
    from aerohook import dynamics
    from aerohook.sim.plant import Plant

    prm = params.default()
    plant = Plant(prm)
    xi0, nu0, w0 = plant.xi, plant.nu, plant.rotor_w
    plant.step([55.0, 55.0, 55.0, 55.0], (0.01, -0.02), dt=1e-3, n=20)
    xi, nu, w = dynamics.step(prm, xi0, nu0, w0, [55.0] * 4, (0.01, -0.02), dt=1e-3, n=20)
    np.testing.assert_array_equal(xi, plant.xi)
    np.testing.assert_array_equal(nu, plant.nu)
    np.testing.assert_array_equal(w, plant.rotor_w)
