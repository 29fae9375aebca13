"""The straight-line ABA kernel (ah_lane_aba: joint accelerations from dot products
of what the inward pass and the base solve already hold, the velocity-product terms'
zeros skipped) against Pinocchio's general articulated-body algorithm to 1e-12, both
as the single call and inside the world (its derivative runs the kernel on the poses
of its own contact kinematics), and the branch-free finiteness check every entry
point uses."""
from __future__ import annotations


import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook import dynamics, params
from aerohook.core.ffi import ffi, lib
from aerohook.sim.plant import PlantConfig
from aerohook.sim.world import World

pin_model = pytest.importorskip("helpers.pin_model")
from helpers.random_vehicle import random_vehicle  # noqa: E402

P = params.default()


def _rel(got: np.ndarray, want: np.ndarray) -> float:
    """Largest error relative to the reference's size per block (a_W, omega_dot,
    theta_ddot differ by orders of magnitude), with a floor of 1."""
    return max(np.linalg.norm(got[s] - want[s]) / max(np.linalg.norm(want[s]), 1.0)
               for s in (slice(0, 3), slice(3, 6), slice(6, 8)))


def _vehicle(rng: np.random.Generator) -> dict:
    """Other masses, off-centre CoMs, rotated principal axes and DH rows than the default's."""
    return random_vehicle(P.to_dict(), rng)


def _state(rng: np.random.Generator, theta_span: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q = np.roll(Rotation.random(random_state=rng).as_quat(), 1)
    xi = np.concatenate([rng.uniform(-5, 5, 3), q, rng.uniform(-theta_span, theta_span, 2)])
    scale = 10.0 ** rng.uniform(-1, 1)
    nu = np.concatenate([rng.normal(scale=5 * scale, size=3), rng.normal(scale=10 * scale, size=3),
                         rng.normal(scale=20 * scale, size=2)])
    u = np.concatenate([rng.normal(scale=5.0, size=2), [rng.uniform(0, 60)], rng.normal(scale=0.5, size=5)])
    return xi, nu, u


def test_single_aba_matches_pinocchio_to_1e_12_for_random_vehicles():
    rng = np.random.default_rng(1607)
    for trial in range(4):
        d = P.to_dict() if trial == 0 else _vehicle(rng)
        p = params.Params.from_dict(d)
        model, data = pin_model.build(d)
        for _ in range(150):
            xi, nu, u = _state(rng, 2 * np.pi)
            assert _rel(dynamics.aba(p, xi, nu, u), pin_model.aba(model, data, xi, nu, u)) < 1e-12


def test_the_worlds_derivative_is_pinocchios_aba_away_from_every_contact():
    # no rotor, drag, friction or limit forces and nothing to touch: u_B = 0, so the
    # truth's nu_dot is the forward dynamics alone, on the world's own poses
    cfg = PlantConfig(rotor_forces=False, drag=False, joint_friction=False, joint_limits=False)
    model, data = pin_model.build(P.to_dict())
    rng = np.random.default_rng(1608)
    w = World(P, cfg, pallet=False)
    for _ in range(100):
        xi, nu, _u = _state(rng, 1.0)
        xi[2] = 50.0 + abs(xi[2])  # far above the ground
        w.set_state(xi, nu, 0.0)
        tr = w.truth()
        assert np.allclose(tr.xi, xi, rtol=0, atol=1e-14)  # as set (the quaternion renormalised)
        assert _rel(tr.nu_dot, pin_model.aba(model, data, tr.xi, tr.nu, np.zeros(8))) < 1e-12


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_all_finite_finds_a_bad_value_anywhere(bad):
    for n in (1, 2, 3, 8, 29):
        for k in range(n):
            x = np.linspace(-1e308, 1e308, n)
            x[k] = bad
            assert lib.ah_all_finite(ffi.cast("double *", ffi.from_buffer(x)), n) == 0


def test_all_finite_accepts_every_finite_value_and_refuses_bad_arguments():
    x = np.array([0.0, -0.0, 5e-324, -5e-324, 1.7976931348623157e308, -1.7976931348623157e308, 1.0, -3.5])
    ptr = ffi.cast("double *", ffi.from_buffer(x))
    assert lib.ah_all_finite(ptr, len(x)) == 1
    assert lib.ah_all_finite(ptr, 0) == 1
    assert lib.ah_all_finite(ptr, -1) == 0
    assert lib.ah_all_finite(ffi.NULL, 3) == 0
