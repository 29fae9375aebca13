"""aerohook.dynamics (C ABA, RNEA, CRBA, kinematics) against Pinocchio, a multibody
library nobody here wrote, and against laws every rigid-body model must obey.

The Pinocchio model comes from the same parameter dict (tests/helpers/pin_model.py). Besides
the default vehicle, randomized vehicles (off-centre base CoM, full inertia tensors,
non-zero DH a and theta offsets) exercise what the default's zeros would hide.
"""
from __future__ import annotations

import copy

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from helpers import pin_model
from aerohook import dynamics, params
from aerohook.core.ffi import CoreError

P = params.default()
MODEL, DATA = pin_model.build(P.to_dict())
RTOL = 1e-9


def random_states(rng: np.random.Generator, n: int):
    """n (xi, nu, u_B) triples: any attitude, joint angles far past the limits, high rates."""
    qs = np.roll(Rotation.random(n, random_state=rng).as_quat(), 1, axis=1)
    for k in range(n):
        xi = np.concatenate([rng.uniform(-20, 20, 3), qs[k], rng.uniform(-2 * np.pi, 2 * np.pi, 2)])
        scale = 10.0 ** rng.uniform(-1, 1)  # gentle to violent motion
        nu = np.concatenate([rng.normal(scale=5 * scale, size=3), rng.normal(scale=10 * scale, size=3),
                             rng.normal(scale=20 * scale, size=2)])
        u = np.concatenate([rng.normal(scale=5.0, size=2), [rng.uniform(0, 60)], rng.normal(scale=0.5, size=3),
                            rng.normal(scale=0.5, size=2)])
        yield xi, nu, u


def random_vehicle(rng: np.random.Generator) -> params.Params:
    d = copy.deepcopy(P.to_dict())
    for b in d["bodies"]:
        b["mass"] *= rng.uniform(0.5, 2.0)
        b["com"] = list(np.asarray(b["com"]) + rng.normal(scale=0.03, size=3))
        # a physical (triangle-inequality) full tensor: point masses scattered at the body's size
        size = np.sqrt(np.trace(b["inertia"]) / b["mass"])
        pts = rng.normal(scale=size, size=(4, 3))
        inertia = sum(b["mass"] / 4 * (pt @ pt * np.eye(3) - np.outer(pt, pt)) for pt in pts)
        b["inertia"] = (0.5 * (inertia + inertia.T)).tolist()
    for row in d["dh"]:
        row["a"] = float(rng.normal(scale=0.05))
        row["d"] = float(row["d"] + rng.normal(scale=0.02))
        row["theta_offset"] = float(rng.uniform(-np.pi, np.pi))
    return params.Params.from_dict(d)


def rel_err(got: np.ndarray, want: np.ndarray) -> float:
    """Largest error relative to the size of the reference, block by block (a_W,
    omega_dot, theta_ddot differ by orders of magnitude), with a floor of 1."""
    worst = 0.0
    for sl in (slice(0, 3), slice(3, 6), slice(6, 8)):
        worst = max(worst, np.linalg.norm(got[sl] - want[sl]) / max(np.linalg.norm(want[sl]), 1.0))
    return worst


# ---------------------------------------------------------------- forward dynamics
def test_aba_matches_pinocchio_at_1000_states():
    rng = np.random.default_rng(31)
    errs = [rel_err(dynamics.aba(P, xi, nu, u), pin_model.aba(MODEL, DATA, xi, nu, u))
            for xi, nu, u in random_states(rng, 1000)]
    assert max(errs) < RTOL, f"worst relative error {max(errs):.3g}"


def test_aba_matches_pinocchio_for_random_vehicles():
    rng = np.random.default_rng(32)
    for _ in range(10):
        p = random_vehicle(rng)
        model, data = pin_model.build(p.to_dict())
        for xi, nu, u in random_states(rng, 30):
            assert rel_err(dynamics.aba(p, xi, nu, u), pin_model.aba(model, data, xi, nu, u)) < RTOL


def test_aba_free_fall_and_static_hover():
    # no input: every body falls with g; hover: u_B holding the total weight at rest
    xi = np.array([0, 0, 1, 1, 0, 0, 0, 0, 0.0])
    a = dynamics.aba(P, xi, np.zeros(8), np.zeros(8))
    assert np.allclose(a, [0, 0, -P["gravity"], 0, 0, 0, 0, 0], atol=1e-12)
    # arm hanging straight down: the CoMs lie on the z axis of {B} (default params)
    u = np.zeros(8)
    u[2] = P.total_mass * P["gravity"]
    assert np.allclose(dynamics.aba(P, xi, np.zeros(8), u), 0.0, atol=1e-12)


def test_spec_lagrange_entry_point_agrees_with_aba():
    # SPEC section 6 names aerohook.dynamics.lagrange; mapped to nu_dot it must give ABA's answer
    rng = np.random.default_rng(40)
    for xi, nu, u in random_states(rng, 20):
        xi_dot = dynamics.xi_dot_from_nu(xi, nu)
        nd = dynamics.nu_dot_from_xi_ddot(xi, xi_dot, dynamics.lagrange(P, xi, xi_dot, u))
        assert rel_err(nd, dynamics.aba(P, xi, nu, u)) < RTOL


# ---------------------------------------------------------------- inverse dynamics
def test_rnea_matches_pinocchio():
    rng = np.random.default_rng(33)
    for xi, nu, _ in random_states(rng, 300):
        nu_dot = rng.normal(scale=20.0, size=8)
        assert rel_err(dynamics.rnea(P, xi, nu, nu_dot), pin_model.rnea(MODEL, DATA, xi, nu, nu_dot)) < RTOL
    p = random_vehicle(rng)
    model, data = pin_model.build(p.to_dict())
    for xi, nu, _ in random_states(rng, 100):
        nu_dot = rng.normal(scale=20.0, size=8)
        assert rel_err(dynamics.rnea(p, xi, nu, nu_dot), pin_model.rnea(model, data, xi, nu, nu_dot)) < RTOL


def test_rnea_inverts_aba():
    rng = np.random.default_rng(34)
    for p in (P, random_vehicle(rng)):
        for xi, nu, u in random_states(rng, 300):
            back = dynamics.rnea(p, xi, nu, dynamics.aba(p, xi, nu, u))
            assert np.max(np.abs(back - u)) <= 1e-10 * max(1.0, np.max(np.abs(u)))


# ---------------------------------------------------------------- mass matrix
def test_mass_matrix_matches_crba_and_is_spd():
    rng = np.random.default_rng(35)
    for p in (P, random_vehicle(rng)):
        model, data = pin_model.build(p.to_dict())
        for xi, _, _ in random_states(rng, 200):
            m = dynamics.mass_matrix(p, xi)
            ref = pin_model.mass_matrix_nu(model, data, xi)
            assert np.max(np.abs(m - ref)) <= 1e-12 * np.max(np.abs(ref))
            assert np.array_equal(m, m.T)
            assert np.linalg.eigvalsh(m).min() > 0.0
            # the translational block is the total mass in every attitude
            assert np.allclose(m[:3, :3], p.total_mass * np.eye(3), rtol=1e-13, atol=1e-13)


def test_mass_matrix_is_the_linear_part_of_rnea_and_the_kinetic_energy():
    # at nu = 0 the generalized force conjugate to nu, [R f_t; tau_t; tau_J], is
    # M nu_dot + gravity terms; and 1/2 nu^T M nu is the kinetic energy of the bodies
    rng = np.random.default_rng(36)
    for xi, nu, _ in random_states(rng, 50):
        r = pin_model.rot(xi)
        nu_dot = rng.normal(size=8)
        g = dynamics.rnea(P, xi, np.zeros(8), np.zeros(8))
        f = dynamics.rnea(P, xi, np.zeros(8), nu_dot) - g
        f[:3] = r @ f[:3]
        m = dynamics.mass_matrix(P, xi)
        assert np.allclose(m @ nu_dot, f, rtol=1e-11, atol=1e-11)
        qp, v = pin_model.to_pin(xi, nu)
        ek = pin.computeKineticEnergy(MODEL, DATA, qp, v)
        assert 0.5 * nu @ m @ nu == pytest.approx(ek, rel=1e-11)


# ---------------------------------------------------------------- kinematics
def test_kinematics_matches_pinocchio_frames_and_velocities():
    rng = np.random.default_rng(37)
    for p in (P, random_vehicle(rng)):
        model, data = pin_model.build(p.to_dict())
        hook = model.getFrameId("hook")
        bodies = p.to_dict()["bodies"]
        for xi, nu, _ in random_states(rng, 100):
            k = dynamics.kinematics(p, xi)
            qp, v = pin_model.to_pin(xi, nu)
            pin.forwardKinematics(model, data, qp, v)
            pin.updateFramePlacements(model, data)
            for i in range(3):  # joints 1..3 of pinocchio carry {B}, {L1}, {L2}
                omi = data.oMi[i + 1]
                assert np.allclose(k["T_W"][i], omi.homogeneous, atol=1e-12)
                assert np.allclose(k["com_W"][i], omi.act(np.asarray(bodies[i]["com"])), atol=1e-12)
            assert np.allclose(k["T_W"][3], data.oMf[hook].homogeneous, atol=1e-12)
            assert np.allclose(k["hook_W"], data.oMf[hook].translation, atol=1e-12)
            # CoM and angular velocities in {W}: J_nu nu against pinocchio's body twists
            vel = k["J_nu"] @ nu
            for i in range(3):
                omi, vi = data.oMi[i + 1], data.v[i + 1]
                com = np.asarray(bodies[i]["com"])
                v_com = omi.rotation @ (vi.linear + np.cross(vi.angular, com))
                tol = 1e-11 * max(1.0, np.linalg.norm(nu))
                assert np.allclose(vel[3 * i:3 * i + 3], v_com, atol=tol)
                assert np.allclose(vel[9 + 3 * i:12 + 3 * i], omi.rotation @ vi.angular, atol=tol)
            hv = pin.getFrameVelocity(model, data, hook, pin.LOCAL_WORLD_ALIGNED)
            assert np.allclose(k["J_hook_nu"] @ nu, np.concatenate([hv.linear, hv.angular]), atol=tol)
            # the thesis's system Jacobian (eqs 3.48-3.50) on xi_dot gives the same velocities
            vx = k["J_xi"] @ dynamics.xi_dot_from_nu(xi, nu)
            assert np.allclose(vx[:9], vel[:9], atol=tol)
            for i in range(3):
                assert abs(vx[9 + 4 * i]) <= tol  # the d|q|^2/dt row vanishes on |q| = 1
                assert np.allclose(vx[10 + 4 * i:13 + 4 * i], vel[9 + 3 * i:12 + 3 * i], atol=tol)


def test_fixed_base_jacobians_are_derivatives_of_the_chain():
    # ^L0 J_t,i and ^L0 J_w,i (eqs 3.35, 3.38) against central differences of the DH
    # chain built by scipy in pin_model
    rng = np.random.default_rng(38)
    d = P.to_dict()
    com = [np.asarray(b["com"]) for b in d["bodies"]]

    def chain(theta):
        t1 = pin_model.dh_placement(d["dh"][0], theta[0])
        t2 = t1 @ pin_model.dh_placement(d["dh"][1], theta[1])
        return [np.eye(4), t1, t2, t2 @ pin_model.dh_placement(d["dh"][2])]

    for _ in range(20):
        th = rng.uniform(-np.pi, np.pi, 2)
        xi = np.concatenate([np.zeros(3), [1, 0, 0, 0], th])
        k = dynamics.kinematics(P, xi)
        h = 1e-6
        for j in range(2):
            e = np.zeros(2)
            e[j] = h
            tp, tm = chain(th + e), chain(th - e)
            for i in range(3):
                dr = (tp[i][:3, :3] @ com[i] + tp[i][:3, 3] - tm[i][:3, :3] @ com[i] - tm[i][:3, 3]) / (2 * h)
                assert np.allclose(k["Jt_L0"][i][:, j], dr, atol=1e-9)
                dR = (tp[i][:3, :3] - tm[i][:3, :3]) / (2 * h) @ chain(th)[i][:3, :3].T
                w = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
                assert np.allclose(k["Jw_L0"][i][:, j], w, atol=1e-9)
            dh_ = (tp[3][:3, 3] - tm[3][:3, 3]) / (2 * h)
            assert np.allclose(k["Jt_hook_L0"][:, j], dh_, atol=1e-9)


def test_zero_position_hangs_straight_down():
    # SPEC: at theta = 0 the hook is l0 + l1 + l2 below the base CoM
    arm = P["arm"]
    k = dynamics.kinematics(P, np.array([1, 2, 3, 1, 0, 0, 0, 0, 0.0]))
    assert np.allclose(k["hook_W"], [1, 2, 3 - (arm["l0"] + arm["l1"] + arm["l2"])], atol=1e-15)


# ---------------------------------------------------------------- conversions
def test_xi_dot_and_nu_dot_conversions_match_scipy_rotations():
    # q(t) = 2 q0 (x) exp(a t) (x) exp(b t): omega_B(0) = a + b, omega_dot_B(0) = a x b;
    # the factor 2 checks the |q| != 1 branch
    rng = np.random.default_rng(39)
    for _ in range(20):
        q0 = Rotation.random(random_state=rng)
        a, b = rng.normal(size=3), rng.normal(size=3)

        def q(t):
            return 2.0 * np.roll((q0 * Rotation.from_rotvec(a * t) * Rotation.from_rotvec(b * t)).as_quat(), 1)

        h = 1e-4
        qd = (q(h) - q(-h)) / (2 * h)
        qdd = (q(h) - 2 * q(0) + q(-h)) / h ** 2
        xi = np.concatenate([[0, 0, 0], q(0), [0.3, -0.2]])
        nu = np.concatenate([rng.normal(size=3), a + b, [1.0, 2.0]])
        xi_dot = dynamics.xi_dot_from_nu(xi, nu)
        assert np.allclose(xi_dot[3:7], qd, atol=1e-7)
        assert np.array_equal(xi_dot[[0, 1, 2, 7, 8]], nu[[0, 1, 2, 6, 7]])
        xi_ddot = np.concatenate([[1, 2, 3], qdd, [4, 5]])
        nd = dynamics.nu_dot_from_xi_ddot(xi, xi_dot, xi_ddot)
        assert np.allclose(nd[3:6], np.cross(a, b), atol=1e-6)
        assert np.array_equal(nd[[0, 1, 2, 6, 7]], [1, 2, 3, 4, 5])


# ---------------------------------------------------------------- bad input
def test_bad_input_is_rejected():
    xi = np.array([0, 0, 1, 1, 0, 0, 0, 0.1, 0.2])
    nu, u = np.zeros(8), np.zeros(8)
    for bad in ("xi", "nu", "u"):
        args = {"xi": xi.copy(), "nu": nu.copy(), "u": u.copy()}
        args[bad][1] = np.nan
        with pytest.raises(CoreError, match="NaN"):
            dynamics.aba(P, args["xi"], args["nu"], args["u"])
        with pytest.raises(CoreError, match="NaN"):
            dynamics.rnea(P, args["xi"], args["nu"], args["u"])
    bad_xi = xi.copy()
    bad_xi[4] = np.inf
    for fn in (dynamics.mass_matrix, dynamics.kinematics):
        with pytest.raises(CoreError, match="NaN"):
            fn(P, bad_xi)
    zero_q = xi.copy()
    zero_q[3:7] = 0.0
    with pytest.raises(CoreError, match="singular"):
        dynamics.aba(P, zero_q, nu, u)
    with pytest.raises(ValueError, match="shape"):
        dynamics.aba(P, xi[:8], nu, u)


def test_model_is_cached_per_params_and_dicts_work():
    assert dynamics.model_of(P) is dynamics.model_of(P)
    xi = np.array([0, 0, 1, 0.9, 0.1, 0.3, 0.2, 0.4, -0.5])
    xi[3:7] /= np.linalg.norm(xi[3:7])
    nu, u = np.arange(8.0), np.ones(8)
    assert np.array_equal(dynamics.aba(P.to_dict(), xi, nu, u), dynamics.aba(P, xi, nu, u))
