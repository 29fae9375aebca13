"""aerohook.rotation against scipy.spatial.transform.Rotation and against the
algebraic properties every rotation must have (hypothesis)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from aerohook import rotation as R
from vectors import rotation_vectors

V = rotation_vectors.make()


def same_rotation(q1, q2, tol):
    q1, q2 = np.asarray(q1), np.asarray(q2)
    return min(np.max(np.abs(q1 - q2)), np.max(np.abs(q1 + q2))) <= tol


finite = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
quats = arrays(np.float64, 4, elements=finite).filter(lambda q: np.linalg.norm(q) > 1e-3).map(
    lambda q: q / np.linalg.norm(q))
vecs = arrays(np.float64, 3, elements=st.floats(-10, 10, allow_nan=False, allow_infinity=False))
rates = arrays(np.float64, 3, elements=st.floats(-20, 20, allow_nan=False, allow_infinity=False))


# ---------------------------------------------------------------- against scipy
def test_mul_matches_scipy_composition():
    for p, q, pq in zip(V["p"], V["q"], V["pq"]):
        assert same_rotation(R.mul(p, q), pq, 1e-14)


def test_batched_calls_match_row_by_row():
    assert np.allclose(R.mul(V["p"], V["q"]), np.array([R.mul(p, q) for p, q in zip(V["p"], V["q"])]))
    assert R.to_matrix(V["q"]).shape == (len(V["q"]), 3, 3)


def test_rotate_and_matrix_match_scipy():
    np.testing.assert_allclose(R.rotate(V["q"], V["v"]), V["qv"], atol=1e-13)
    np.testing.assert_allclose(R.to_matrix(V["q"]), V["R"], atol=1e-14)
    np.testing.assert_allclose(R.rotate_inv(V["q"], V["qv"]), V["v"], atol=1e-13)


def test_from_matrix_matches_scipy_including_180_degrees():
    for q, r in zip(V["q"], V["R"]):
        assert same_rotation(R.from_matrix(r), q, 1e-13)
    flip = Rotation.from_rotvec([0.0, np.pi, 0.0])
    assert same_rotation(R.from_matrix(flip.as_matrix()), np.roll(flip.as_quat(), 1), 1e-15)


def test_rotvec_round_trip_against_scipy_near_zero_and_pi():
    for rv, q in zip(V["rv"], V["q_rv"]):
        assert same_rotation(R.from_rotvec(rv), q, 1e-14)
        np.testing.assert_allclose(R.to_rotvec(q), rv, atol=1e-9, rtol=1e-12)
    tiny = np.array([1e-12, -2e-12, 3e-12])
    np.testing.assert_allclose(R.to_rotvec(R.from_rotvec(tiny)), tiny, rtol=1e-12)


def test_to_rotvec_returns_shortest_angle():
    q = np.roll(Rotation.from_rotvec([0.0, 0.0, 3.0]).as_quat(), 1)
    np.testing.assert_allclose(R.to_rotvec(-q), [0.0, 0.0, 3.0], atol=1e-14)


def test_propagate_matches_closed_form_for_constant_rate():
    for q, w, dt, want in zip(V["q"], V["omega"], V["dt"], V["q_prop"]):
        assert same_rotation(R.propagate(q, w, dt), want, 1e-14)
    # many small steps of a constant rate equal one large closed-form rotation
    q0 = V["q"][0]
    w = np.array([0.3, -1.1, 2.0])
    q = q0
    for _ in range(1000):
        q = R.propagate(q, w, 1e-3)
    want = np.roll((Rotation.from_quat(np.roll(q0, -1)) * Rotation.from_rotvec(w * 1.0)).as_quat(), 1)
    assert same_rotation(q, want, 1e-12)


def test_propagate_with_zero_rate_is_exact():
    for q in V["q"]:
        assert np.max(np.abs(R.propagate(q, np.zeros(3), 0.01) - q)) <= 1e-15


def test_omega_matrix_is_right_multiplication():
    for q, w, dt, want in zip(V["q"], V["omega"], V["dt"], V["q_prop"]):
        assert same_rotation(R.omega_matrix(w, dt) @ q, want, 1e-14)
    # omega -> 0: the identity, no division by zero
    np.testing.assert_array_equal(R.omega_matrix(np.zeros(3), 0.01), np.eye(4))


def test_xi_gives_the_quaternion_derivative():
    # q_dot = 0.5 Xi(q) omega equals the central difference of the exact propagation
    q, w, h = V["q"][3], np.array([0.4, -0.2, 0.9]), 1e-6
    numeric = (R.propagate(q, w, h) - R.propagate(q, w, -h)) / (2 * h)
    np.testing.assert_allclose(0.5 * R.xi(q) @ w, numeric, atol=1e-9)


def test_grp_matches_scipy_mrp_and_gibbs():
    np.testing.assert_allclose(R.to_grp(V["grp_q"], a=1.0, f=4.0), V["grp_a1f4"], atol=1e-12)
    np.testing.assert_allclose(R.to_grp(V["grp_q"], a=0.0, f=2.0), V["grp_a0f2"], rtol=1e-12, atol=1e-9)


def test_dh_transform_matches_scipy_composition():
    for row, want in zip(V["dh_in"], V["dh_T"]):
        got = R.dh_transform({"alpha": row[0], "a": row[1], "d": row[2]}, row[3])
        np.testing.assert_allclose(got, want, atol=1e-14)


def test_dh_chain_is_the_product_of_the_rows():
    rows = [{"alpha": 0.0, "a": 0.0, "d": -0.105}, {"alpha": -np.pi / 2, "a": 0.0, "d": 0.0},
            {"alpha": np.pi / 2, "a": 0.0, "d": -0.2}]
    th = [0.3, -0.7, 0.0]
    chain = R.dh_chain(rows, th)
    t = np.eye(4)
    for i, row in enumerate(rows):
        t = t @ rotation_vectors.modified_dh(row["alpha"], row["a"], row["d"], th[i])
        np.testing.assert_allclose(chain[i], t, atol=1e-15)


# ---------------------------------------------------------------- properties
@settings(max_examples=300, deadline=None)
@given(quats)
def test_matrix_is_orthonormal_with_unit_determinant(q):
    r = R.to_matrix(q)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
    assert abs(np.linalg.det(r) - 1.0) < 1e-14


@settings(max_examples=300, deadline=None)
@given(quats)
def test_quaternion_times_conjugate_is_identity(q):
    np.testing.assert_allclose(R.mul(q, R.conj(q)), [1.0, 0.0, 0.0, 0.0], atol=1e-15)


@settings(max_examples=300, deadline=None)
@given(quats, vecs)
def test_rotate_equals_matrix_product(q, v):
    np.testing.assert_allclose(R.rotate(q, v), R.to_matrix(q) @ v, atol=1e-13)


@settings(max_examples=300, deadline=None)
@given(quats, rates, st.floats(1e-4, 0.1))
def test_propagate_matches_scipy_for_constant_rate(q, w, dt):
    want = np.roll((Rotation.from_quat(np.roll(q, -1)) * Rotation.from_rotvec(w * dt)).as_quat(), 1)
    assert same_rotation(R.propagate(q, w, dt), want, 1e-14)


@settings(max_examples=300, deadline=None)
@given(vecs.filter(lambda v: np.linalg.norm(v) > 1e-9), st.floats(0.0, np.deg2rad(170.0)), st.sampled_from([0.0, 1.0]))
def test_grp_round_trip_up_to_170_degrees(axis, angle, a):
    f = 2.0 * (a + 1.0)
    dq = R.from_rotvec(axis / np.linalg.norm(axis) * angle)
    back = R.from_grp(R.to_grp(dq, a=a, f=f), a=a, f=f)
    np.testing.assert_allclose(back, dq, atol=1e-12)
    # also with the default f = 4 for a = 0: the map stays invertible
    back4 = R.from_grp(R.to_grp(dq, a=a), a=a)
    np.testing.assert_allclose(back4, dq, atol=1e-12)


# ---------------------------------------------------------------- bad input
def test_bad_input_is_rejected_with_a_clear_error():
    with pytest.raises(ValueError, match="last dimension 4"):
        R.mul([1, 0, 0], [1, 0, 0, 0])
    with pytest.raises(ValueError, match="NaN"):
        R.rotate([np.nan, 0, 0, 1], [1, 0, 0])
    with pytest.raises(Exception, match="singular"):
        R.normalize([0.0, 0.0, 0.0, 0.0])
    with pytest.raises(Exception, match="singular"):
        R.to_grp([-1.0, 0.0, 0.0, 0.0], a=1.0)
