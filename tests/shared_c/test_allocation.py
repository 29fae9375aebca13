"""Control allocation against the rotor physics written out independently here:
sum of rotor forces and of their moments s_i x f_i about the base CoM, plus the
drag torques, from the parameter dict (SPEC rotor convention)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerohook import params
from aerohook.allocation import Allocator

P = params.default().to_dict()
POS = np.asarray(P["rotors"]["positions"])
SPIN = np.asarray(P["rotors"]["spin"], dtype=float)
KT, KR, KTAU = P["rotors"]["k_t"], P["rotors"]["k_r"], P["rotors"]["k_tau"]


def wrench_of(f: np.ndarray) -> np.ndarray:
    """[T, tau] of rotor thrusts f from first principles."""
    forces = np.outer(f, [0.0, 0.0, 1.0])
    tau = np.cross(POS, forces).sum(axis=0)
    tau[2] += np.sum(-SPIN * KTAU / KT * f)   # yaw drag torque -d_i k_tau w^2, w^2 = f/k_t
    return np.array([f.sum(), *tau])


@pytest.fixture(scope="module")
def al() -> Allocator:
    return Allocator()


def test_mixing_matrix_matches_the_rotor_physics(al):
    for i in range(4):
        e = np.zeros(4)
        e[i] = 1.0
        np.testing.assert_allclose(al.matrix[:, i], wrench_of(e), atol=1e-15)
    assert al.f_max == pytest.approx(KT * (KR * 100) ** 2)


@settings(max_examples=200, deadline=None)
@given(st.floats(5.0, 25.0), st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-0.02, 0.02))
def test_unsaturated_requests_are_met_exactly(al, thrust, tx, ty, tz):
    res = al.solve(thrust, [tx, ty, tz])
    if not (res.yaw_reduced or res.thrust_shifted or res.roll_pitch_reduced):
        np.testing.assert_allclose(wrench_of(res.thrusts), [thrust, tx, ty, tz], atol=1e-10)
        np.testing.assert_allclose(res.achieved, [thrust, tx, ty, tz], atol=1e-10)


def test_hover_allocation_is_uneven_for_the_offset_com(al):
    weight = params.default().total_mass * P["gravity"]
    res = al.solve(weight, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(wrench_of(res.thrusts), [weight, 0, 0, 0], atol=1e-10)
    # the CoM sits 4 mm forward: the front rotors carry more than the rear ones
    assert res.thrusts[0] > res.thrusts[1] and res.thrusts[2] > res.thrusts[3]
    np.testing.assert_allclose(res.throttles, np.sqrt(res.thrusts / KT) / KR, rtol=1e-12)
    assert np.all(np.abs(res.throttles - 51.0) < 1.5)


def test_large_yaw_is_reduced_first_and_roll_pitch_kept(al):
    res = al.solve(15.0, [0.2, -0.1, 5.0])
    assert res.yaw_reduced and not res.roll_pitch_reduced
    np.testing.assert_allclose(res.achieved[:3], [15.0, 0.2, -0.1], atol=1e-9)
    assert 0 < res.achieved[3] < 5.0
    assert np.all(res.thrusts >= -1e-12) and np.all(res.thrusts <= al.f_max + 1e-9)


def test_low_thrust_is_shifted_to_make_room_for_roll(al):
    res = al.solve(0.0, [0.5, 0.0, 0.0])
    assert res.thrust_shifted and not res.roll_pitch_reduced
    np.testing.assert_allclose(res.achieved[1:3], [0.5, 0.0], atol=1e-9)
    assert np.all(res.thrusts >= -1e-12)


def test_impossible_roll_pitch_is_scaled_keeping_its_direction(al):
    res = al.solve(20.0, [30.0, 15.0, 0.0])
    assert res.roll_pitch_reduced
    assert res.achieved[1] / res.achieved[2] == pytest.approx(2.0, rel=1e-6)
    assert np.all(res.thrusts >= -1e-12) and np.all(res.thrusts <= al.f_max + 1e-9)
    # and it is the largest that fits: 1 % more roll/pitch is infeasible at every thrust
    more = res.achieved[1:3] * 1.01
    for thrust in np.linspace(0.0, 4 * al.f_max, 4001):
        f = np.linalg.solve(al.matrix, [thrust, *more, 0.0])
        assert np.any(f < -1e-9) or np.any(f > al.f_max + 1e-9)


def test_battery_compensation_raises_throttle_on_a_sagging_pack(al):
    nominal = al.throttle(3.9)
    sag = al.throttle(3.9, battery_v=14.0)
    assert sag == pytest.approx(nominal * 16.0 / 14.0, rel=1e-12)
    assert al.throttle(-1.0) == 0.0 and al.throttle(1e6) == 100.0


def test_nan_request_is_rejected(al):
    with pytest.raises(Exception, match="NaN"):
        al.solve(float("nan"), [0, 0, 0])
