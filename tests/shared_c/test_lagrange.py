"""The thesis's Euler-Lagrange model (aerohook.lagrange_model, shared_c ah_lagrange)
against Pinocchio and against the physical laws it must obey.

Independent references: Pinocchio's ABA and energies (tests/helpers/pin_model.py builds
the model from the parameter dict), a literal numpy J^T M_L J (eqs 3.48-3.59) built
on Pinocchio's kinematics, and finite differences of that literal M (test-only, to
check the C core's exact dual-number derivatives).
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest

from helpers import pin_model
from aerohook import lagrange_model as lg
from aerohook import params as ah_params
from aerohook.core.ffi import CoreError

SEED = 20261213


@dataclass
class Vehicle:
    P: ah_params.Params
    D: dict
    model: pin.Model
    data: pin.Data


def _vehicle(d: dict) -> Vehicle:
    p = ah_params.Params.from_dict(d)
    return Vehicle(p, p.to_dict(), *pin_model.build(d))


def _perturbed(d: dict) -> dict:
    """Off-centre base CoM, full inertia tensors, non-zero DH a and theta offsets: the
    default vehicle leaves these code paths at zero."""
    rng = np.random.default_rng(SEED - 1)
    d = copy.deepcopy(d)
    for b in d["bodies"]:
        b["com"] = list(np.asarray(b["com"], float) + rng.normal(scale=0.03, size=3))
        a = rng.normal(size=(3, 3))
        rot = np.linalg.qr(a)[0]
        inertia = rot @ np.asarray(b["inertia"], float) @ rot.T
        b["inertia"] = (0.5 * (inertia + inertia.T)).tolist()  # exactly symmetric
    for row in d["dh"]:
        row["a"] = float(rng.normal(scale=0.05))
        row["theta_offset"] = float(rng.uniform(-np.pi, np.pi))
    return d


_DEFAULT = ah_params.default().to_dict()
VEHICLES = {"default": _vehicle(_DEFAULT), "perturbed": _vehicle(_perturbed(_DEFAULT))}


@pytest.fixture(params=sorted(VEHICLES))
def veh(request) -> Vehicle:
    return VEHICLES[request.param]


# ---------------------------------------------------------------- helpers (numpy)
def skew(v) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def qmul(a, b) -> np.ndarray:
    """Hamilton product, [w, x, y, z]."""
    w1, v1, w2, v2 = a[0], np.asarray(a[1:]), b[0], np.asarray(b[1:])
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def conj(q) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


def rot_poly(q) -> np.ndarray:
    """R(q) of eq 3.12 with the sign fixed, as the polynomial it is (any q)."""
    w, v = q[0], np.asarray(q[1:])
    return (w * w - v @ v) * np.eye(3) + 2.0 * w * skew(v) + 2.0 * np.outer(v, v)


def xi_mat(q) -> np.ndarray:
    """Xi(q) of eq 3.15 (4x3)."""
    return np.vstack([-np.asarray(q[1:]), q[0] * np.eye(3) + skew(q[1:])])


def qotimes_t(q) -> np.ndarray:
    """[q]_otimes^T of eq 3.19 (4x4): rows q^T and Psi(q)^T (eq 3.20)."""
    v = np.asarray(q[1:])
    return np.vstack([np.asarray(q), np.hstack([-v[:, None], q[0] * np.eye(3) + skew(v)])])


def random_state(rng, scale: float = 1.0):
    """(xi, nu, xi_dot, u_B): any attitude, joint angles over the full circle, high rates."""
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    xi = np.concatenate([rng.normal(size=3), q, rng.uniform(-np.pi, np.pi, 2)])
    nu = np.concatenate([rng.normal(scale=5.0, size=3), rng.normal(scale=8.0 * scale, size=3),
                         rng.normal(scale=15.0 * scale, size=2)])
    u = rng.normal(size=8) * np.array([5.0, 5.0, 20.0, 0.5, 0.5, 0.5, 0.3, 0.3])
    return xi, nu, xi_dot_of(xi, nu), u


def xi_dot_of(xi, nu) -> np.ndarray:
    """xi_dot from nu: q_dot = 1/2 q (x) [0, omega] (eq 3.15), so q . q_dot = 0."""
    return np.concatenate([nu[:3], 0.5 * qmul(xi[3:7], np.r_[0.0, nu[3:6]]), nu[6:8]])


def nu_dot_of(xi, xi_ddot) -> np.ndarray:
    """a_W = r_ddot, omega_dot_B = 2 vec(q* (x) q_ddot) (the q_dot* (x) q_dot term is scalar)."""
    w_dot = 2.0 * qmul(conj(xi[3:7]), xi_ddot[3:7])[1:]
    return np.concatenate([xi_ddot[:3], w_dot, xi_ddot[7:9]])


def xi_ddot_of(xi, nu, nu_dot) -> np.ndarray:
    """q_ddot = 1/2 (q_dot (x) [0, omega] + q (x) [0, omega_dot])."""
    q = xi[3:7]
    q_dot = 0.5 * qmul(q, np.r_[0.0, nu[3:6]])
    q_ddot = 0.5 * (qmul(q_dot, np.r_[0.0, nu[3:6]]) + qmul(q, np.r_[0.0, nu_dot[3:6]]))
    return np.concatenate([nu_dot[:3], q_ddot, nu_dot[6:8]])


def body_kinematics_l0(veh: Vehicle, theta):
    """Pinocchio's {L0} kinematics of the three bodies at joint angles theta:
    CoMs c (3,3), rotations (3,3,3), CoM Jacobians Jt (3,3,2), angular Jw (3,3,2)."""
    qp = np.concatenate([np.zeros(3), [0.0, 0.0, 0.0, 1.0], theta])
    model, data, D = veh.model, veh.data, veh.D
    pin.computeJointJacobians(model, data, qp)
    c, rr = np.zeros((3, 3)), np.zeros((3, 3, 3))
    jt, jw = np.zeros((3, 3, 2)), np.zeros((3, 3, 2))
    for b in range(3):
        o = data.oMi[b + 1]
        c[b] = o.rotation @ np.asarray(D["bodies"][b]["com"]) + o.translation
        rr[b] = o.rotation
        if b > 0:
            j = pin.getJointJacobian(model, data, b + 1, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:, 6:8]
            jw[b] = j[3:]
            jt[b] = j[:3] - skew(c[b] - o.translation) @ j[3:]
    return c, rr, jt, jw


def literal_mass_matrix(veh: Vehicle, xi, v: float) -> np.ndarray:
    """M = J^T M_L J exactly as eqs 3.48-3.59 print it (R sign fixed), for ANY q."""
    q, D = np.asarray(xi[3:7]), veh.D
    c, rr, jt, jw = body_kinematics_l0(veh, xi[7:9])
    r, xm = rot_poly(q), xi_mat(q)
    rows_t, rows_w, blocks_t, blocks_w = [], [], [], []
    for b in range(3):
        rows_t.append(np.hstack([np.eye(3), -2.0 * r @ skew(c[b]) @ xm.T, r @ jt[b]]))        # eq 3.49
        rows_w.append(np.hstack([np.zeros((4, 3)), 2.0 * qotimes_t(q),
                                 np.vstack([np.zeros((1, 2)), r @ jw[b]])]))                # eq 3.50
        blocks_t.append(D["bodies"][b]["mass"] * np.eye(3))                                 # eq 3.54
        rw = r @ rr[b]
        theta_b = np.zeros((4, 4))
        theta_b[0, 0] = v                                                                   # eq 3.55
        theta_b[1:, 1:] = rw @ np.asarray(D["bodies"][b]["inertia"]) @ rw.T                 # eq 3.56
        blocks_w.append(theta_b)
    jac = np.vstack(rows_t + rows_w)
    ml = np.zeros((21, 21))
    k = 0
    for blk in blocks_t + blocks_w:
        n = blk.shape[0]
        ml[k:k + n, k:k + n] = blk
        k += n
    return jac.T @ ml @ jac                                                                 # eq 3.59


def literal_potential(veh: Vehicle, xi) -> float:
    """E_pot of eq 3.53 in ENU: sum m_i gravity (r_W + R(q) c_i)_z, for any q."""
    D = veh.D
    c, _, _, _ = body_kinematics_l0(veh, xi[7:9])
    r = rot_poly(xi[3:7])
    return float(sum(D["bodies"][b]["mass"] * D["gravity"] * (xi[2] + (r @ c[b])[2]) for b in range(3)))


def rel_err(got, want) -> float:
    return float(np.max(np.abs(np.asarray(got) - want)) / max(np.max(np.abs(want)), 1e-300))


# ---------------------------------------------------------------- against Pinocchio
def test_forward_dynamics_matches_pinocchio_aba_at_1000_states(veh: Vehicle):
    rng = np.random.default_rng(SEED)
    worst = 0.0
    for _ in range(1000):
        xi, nu, xi_dot, u = random_state(rng)
        xi_ddot = lg.lagrange(veh.P, xi, xi_dot, u)
        worst = max(worst, rel_err(nu_dot_of(xi, xi_ddot), pin_model.aba(veh.model, veh.data, xi, nu, u)))
    assert worst < 1e-9


def test_inverse_dynamics_matches_pinocchio(veh: Vehicle):
    rng = np.random.default_rng(SEED + 1)
    for _ in range(200):
        xi, nu, xi_dot, u = random_state(rng)
        xi_ddot = xi_ddot_of(xi, nu, pin_model.aba(veh.model, veh.data, xi, nu, u))
        np.testing.assert_allclose(lg.lagrange_inverse(veh.P, xi, xi_dot, xi_ddot), u, rtol=0,
                                   atol=1e-9 * np.max(np.abs(u)))


def test_energies_match_pinocchio(veh: Vehicle):
    rng = np.random.default_rng(SEED + 2)
    for v in (0.01, 1.0, 100.0):
        for _ in range(50):
            xi, nu, xi_dot, _ = random_state(rng)
            qp, vp = pin_model.to_pin(xi, nu)
            e_kin, e_pot = lg.energy(veh.P, xi, xi_dot, v)
            assert e_kin == pytest.approx(pin.computeKineticEnergy(veh.model, veh.data, qp, vp), rel=1e-12)
            assert e_pot == pytest.approx(pin.computePotentialEnergy(veh.model, veh.data, qp), rel=1e-12, abs=1e-12)


# ---------------------------------------------------------------- the thesis's M, its derivatives, g
def test_mass_matrix_is_the_literal_jacobian_product(veh: Vehicle):
    rng = np.random.default_rng(SEED + 3)
    for v in (0.05, 1.0, 20.0):
        for _ in range(30):
            xi, _, _, _ = random_state(rng)
            m_lit = literal_mass_matrix(veh, xi, v)
            assert rel_err(lg.mass_matrix(veh.P, xi, v), m_lit) < 1e-13


def test_mass_matrix_derivatives_are_exact(veh: Vehicle):
    """dual-number dM/dxi vs central differences of the literal J^T M_L J (also off |q| = 1,
    where only the thesis's own polynomial extension of M gives these numbers)."""
    rng = np.random.default_rng(SEED + 4)
    h = 1e-6
    for _ in range(10):
        xi, _, _, _ = random_state(rng)
        m, dm = lg.mass_matrix_derivative(veh.P, xi, 1.3)
        assert rel_err(m, literal_mass_matrix(veh, xi, 1.3)) < 1e-13
        assert np.all(dm[:3] == 0.0)
        fd = np.empty((9, 9, 9))
        for k in range(9):
            e = np.zeros(9)
            e[k] = h
            fd[k] = (literal_mass_matrix(veh, xi + e, 1.3) - literal_mass_matrix(veh, xi - e, 1.3)) / (2 * h)
        assert np.max(np.abs(dm - fd)) < 1e-7 * np.max(np.abs(dm))


def test_mass_matrix_symmetric_positive_definite_and_singular_without_v(veh: Vehicle):
    rng = np.random.default_rng(SEED + 5)
    for _ in range(100):
        xi, _, _, _ = random_state(rng)
        for v in (1e-3, 1.0, 1e3):
            m = lg.mass_matrix(veh.P, xi, v)
            assert np.array_equal(m, m.T)
            assert np.linalg.eigvalsh(m).min() > 0.0
        # v = 0: the quaternion direction carries no kinetic energy (why eq 3.55 adds v)
        m0 = lg.mass_matrix(veh.P, xi, 0.0)
        assert np.linalg.norm(m0 @ np.r_[0, 0, 0, xi[3:7], 0, 0]) < 1e-12 * np.linalg.norm(m0)


def test_gravity_vector_is_the_gradient_of_the_potential(veh: Vehicle):
    rng = np.random.default_rng(SEED + 6)
    h = 1e-6
    for _ in range(20):
        xi, _, _, _ = random_state(rng)
        g = lg.gravity_vector(veh.P, xi)
        fd = np.empty(9)
        for k in range(9):
            e = np.zeros(9)
            e[k] = h
            fd[k] = (literal_potential(veh, xi + e) - literal_potential(veh, xi - e)) / (2 * h)
        np.testing.assert_allclose(g, fd, rtol=0, atol=1e-7 * np.max(np.abs(g)))
        assert g[2] == pytest.approx(veh.P.total_mass * veh.D["gravity"], rel=1e-15)


def test_coriolis_makes_m_dot_minus_2c_skew_symmetric_and_the_printed_sign_does_not(veh: Vehicle):
    rng = np.random.default_rng(SEED + 7)
    h = 1e-6
    for _ in range(20):
        xi, _, xi_dot, _ = random_state(rng)
        c = lg.coriolis(veh.P, xi, xi_dot)
        # M_dot independently: central difference of M along the motion
        m_dot = (lg.mass_matrix(veh.P, xi + h * xi_dot) - lg.mass_matrix(veh.P, xi - h * xi_dot)) / (2 * h)
        n = m_dot - 2.0 * c
        assert np.max(np.abs(n + n.T)) < 1e-6 * np.max(np.abs(m_dot))
        # eq 3.60 as printed (+ dM_jk/dxi_i) breaks the property
        _, dm = lg.mass_matrix_derivative(veh.P, xi)
        c_printed = 0.5 * (np.einsum("kij,k->ij", dm, xi_dot) + np.einsum("jik,k->ij", dm, xi_dot)
                           + np.einsum("ijk,k->ij", dm, xi_dot))
        n_printed = m_dot - 2.0 * c_printed
        assert np.max(np.abs(n_printed + n_printed.T)) > 1e-2 * np.max(np.abs(m_dot))


def test_force_map_preserves_power(veh: Vehicle):
    """eqs 3.62-3.64 by virtual work: f_xi . xi_dot = f_t . v_B + tau_t . omega_B + tau_J . theta_dot."""
    rng = np.random.default_rng(SEED + 13)
    for _ in range(100):
        xi, nu, xi_dot, u = random_state(rng)
        v_b = pin_model.rot(xi).T @ nu[:3]
        power = u[:3] @ v_b + u[3:6] @ nu[3:6] + u[6:8] @ nu[6:8]
        assert (lg.force_map(xi) @ u) @ xi_dot == pytest.approx(power, rel=1e-12, abs=1e-12)


# ---------------------------------------------------------------- the constraint and v
def test_result_does_not_depend_on_v(veh: Vehicle):
    rng = np.random.default_rng(SEED + 8)
    for _ in range(100):
        xi, _, xi_dot, u = random_state(rng)
        ref = lg.lagrange(veh.P, xi, xi_dot, u, v=1.0)
        for v in (1e-3, 0.1, 10.0, 1e3):
            assert rel_err(lg.lagrange(veh.P, xi, xi_dot, u, v=v), ref) < 1e-9
        # ... while M and C do depend on it
        assert not np.allclose(lg.mass_matrix(veh.P, xi, 10.0), lg.mass_matrix(veh.P, xi, 1.0))


def test_quaternion_constraint_holds_at_second_order(veh: Vehicle):
    rng = np.random.default_rng(SEED + 9)
    for _ in range(200):
        xi, _, xi_dot, u = random_state(rng)
        q_dot = xi_dot[3:7]
        q_ddot = lg.lagrange(veh.P, xi, xi_dot, u)[3:7]
        assert xi[3:7] @ q_ddot == pytest.approx(-(q_dot @ q_dot), rel=1e-12, abs=1e-12)


def test_inverse_of_forward_is_the_identity_and_satisfies_eq_3_77(veh: Vehicle):
    rng = np.random.default_rng(SEED + 10)
    for v in (0.01, 1.0, 100.0):
        for _ in range(100):
            xi, _, xi_dot, u = random_state(rng)
            xi_ddot = lg.lagrange(veh.P, xi, xi_dot, u, v)
            u_back = lg.lagrange_inverse(veh.P, xi, xi_dot, xi_ddot, v)
            np.testing.assert_allclose(u_back, u, rtol=0, atol=1e-10 * np.max(np.abs(u)))
            # eq 3.77 literally: P_u (M xi_ddot + C xi_dot + g - M_F u) = 0
            m = lg.mass_matrix(veh.P, xi, v)
            b = m @ xi_ddot + lg.coriolis(veh.P, xi, xi_dot, v) @ xi_dot + lg.gravity_vector(veh.P, xi)
            j = np.r_[0, 0, 0, 2 * xi[3:7], 0, 0][None, :]
            mi = np.linalg.inv(m)
            p_u = np.eye(9) - j.T @ np.linalg.inv(j @ mi @ j.T) @ j @ mi                   # eq 3.76
            assert np.max(np.abs(p_u @ (b - lg.force_map(xi) @ u))) < 1e-10 * np.max(np.abs(b))


def test_energy_is_conserved_without_inputs(veh: Vehicle):
    """RK4 on (xi, xi_dot) with u_B = 0 for 1 s at 1 kHz, fast tumbling and swinging arm."""
    rng = np.random.default_rng(SEED + 11)
    xi, _, xi_dot, _ = random_state(rng, scale=0.5)
    u = np.zeros(8)

    def f(x):
        return np.concatenate([x[9:], lg.lagrange(veh.P, x[:9], x[9:], u)])

    def total(x):
        return sum(lg.energy(veh.P, x[:9], x[9:]))

    x, dt = np.concatenate([xi, xi_dot]), 1e-3
    e0 = total(x)
    for _ in range(1000):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    kinetic = lg.energy(veh.P, x[:9], x[9:])[0]
    assert abs(total(x) - e0) < 1e-7 * kinetic
    assert abs(np.linalg.norm(x[3:7]) - 1.0) < 1e-9


# ---------------------------------------------------------------- bad input
def test_bad_input_is_refused(veh: Vehicle):
    xi, _, xi_dot, u = random_state(np.random.default_rng(SEED + 12))
    bad = xi.copy()
    bad[8] = np.nan
    with pytest.raises(CoreError, match="NaN"):
        lg.lagrange(veh.P, bad, xi_dot, u)
    with pytest.raises(CoreError, match="NaN"):
        lg.lagrange_inverse(veh.P, xi, xi_dot, np.full(9, np.inf))
    zero_q = xi.copy()
    zero_q[3:7] = 0.0
    with pytest.raises(CoreError, match="singular"):
        lg.mass_matrix(veh.P, zero_q)
    for v in (0.0, -1.0):
        with pytest.raises(CoreError, match="bad argument"):
            lg.lagrange(veh.P, xi, xi_dot, u, v=v)
    with pytest.raises(ValueError, match="shape"):
        lg.lagrange(veh.P, xi[:8], xi_dot, u)
