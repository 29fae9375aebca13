"""aba_batch's vector ABA (ah_dyn_vec_aba.h: four states at a time, with what pass 2
takes from the joint angles alone -- the carried joint columns and the composite
inertias -- from the mass matrix's closed forms with per-call coefficients) on vehicles
whose DH rows have arbitrary twists, offsets and lengths and whose bodies have off-centre
masses and products of inertia: it agrees with the single call (the textbook transforms)
to rounding and with Pinocchio's ABA, and a row still has the same bits wherever it
falls and for any thread count."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook import dynamics as D
from aerohook import params
from helpers.random_vehicle import random_vehicle


def _rel(got: np.ndarray, want: np.ndarray) -> float:
    """Largest error relative to the reference's size per block (a_W, omega_dot,
    theta_ddot differ by orders of magnitude), with a floor of 1."""
    return max(np.linalg.norm(got[s] - want[s]) / max(np.linalg.norm(want[s]), 1.0)
               for s in (slice(0, 3), slice(3, 6), slice(6, 8)))


def _vehicles():
    """The default vehicle, then three with other masses, off-centre CoMs, rotated
    principal axes (products of inertia) and DH rows with arbitrary twists too."""
    rng = np.random.default_rng(41)
    base = params.default().to_dict()
    yield base
    for _trial in range(3):
        yield random_vehicle(base, rng, twist=True)


def _states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    xi = np.zeros((n, 9))
    xi[:, :3] = rng.uniform(-5, 5, (n, 3))
    xi[:, 3:7] = np.roll(Rotation.random(n, random_state=rng).as_quat(), 1, axis=1)
    xi[:, 7:9] = rng.uniform(-2 * np.pi, 2 * np.pi, (n, 2))
    scale = 10.0 ** rng.uniform(-1, 1, (n, 1))
    nu = np.concatenate([rng.normal(scale=5, size=(n, 3)), rng.normal(scale=10, size=(n, 3)),
                         rng.normal(scale=20, size=(n, 2))], axis=1) * scale
    u = np.concatenate([rng.normal(scale=5.0, size=(n, 2)), rng.uniform(0, 60, (n, 1)),
                        rng.normal(scale=0.5, size=(n, 5))], axis=1)
    return xi, nu, u


def test_matches_the_single_call_and_pinocchio_on_random_vehicles():
    pytest.importorskip("pinocchio")
    from helpers import pin_model

    for trial, d in enumerate(_vehicles()):
        p = params.Params.from_dict(d)
        model, data = pin_model.build(d)
        xi, nu, u = _states(83, 50 + trial)
        got = D.aba_batch(p, xi, nu, u, threads=1)
        for k in range(len(xi)):
            single = D.aba(p, xi[k], nu[k], u[k])
            # the batch's closed forms against the single call's transforms: rounding only
            assert _rel(got[k], single) < 1e-12, (trial, k)
            assert _rel(got[k], pin_model.aba(model, data, xi[k], nu[k], u[k])) < 1e-12, (trial, k)


def test_a_row_has_the_same_bits_wherever_it_falls_on_a_random_vehicle():
    d = list(_vehicles())[2]
    p = params.Params.from_dict(d)
    xi, nu, u = _states(1100, 60)   # more than the rows a thread gets at least
    ref = D.aba_batch(p, xi, nu, u, threads=1).copy()
    for start in range(8):   # every place of a group of four and of the padded tail
        for n in range(1, 10):
            s = slice(start, start + n)
            assert np.array_equal(D.aba_batch(p, xi[s], nu[s], u[s], threads=1), ref[s]), (start, n)
    alone = np.array([D.aba_batch(p, xi[k:k + 1], nu[k:k + 1], u[k:k + 1], threads=1)[0] for k in range(len(xi))])
    assert np.array_equal(alone, ref)
    for t in (2, 3):
        assert np.array_equal(D.aba_batch(p, xi, nu, u, threads=t), ref), t
    # a NaN row inside a group goes to the single call alone; its neighbours keep their bits
    bad = nu.copy()
    bad[42, 5] = np.nan
    with pytest.raises(ValueError, match="row 42"):
        D.aba_batch(p, xi, bad, u, threads=1)
    keep = np.arange(len(xi)) != 42
    out = np.full((len(xi), 8), 7.0)
    with pytest.raises(ValueError):
        D.aba_batch(p, xi, bad, u, out=out, threads=1)
    assert np.all(out[42] == 7.0) and np.array_equal(out[keep], ref[keep])
