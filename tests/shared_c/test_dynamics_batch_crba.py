"""mass_matrix_batch's vector CRBA (ah_dyn_vec_crba.h, four states at a time with the
model's constants hoisted): a row comes out the same bit for bit wherever it falls (any
position of a group of four, the n mod 4 tail, a thread chunk's edge, a streamed large
output or out=), a NaN, singular or huge-angle row inside a group leaves the group's
other rows as they were and goes to the single call (its exact error, libm's sine), the
result is exactly symmetric, and it agrees with the single call to rounding and with
Pinocchio's CRBA (a model built from the parameter dict alone, tests/helpers/pin_model.py)
on vehicles with off-centre masses and arbitrary DH rows."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from aerohook import dynamics as D
from aerohook import params


@pytest.fixture(scope="module")
def prm():
    return params.default()


def states(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    xi = np.zeros((n, 9))
    xi[:, :3] = rng.normal(0, 2, (n, 3))
    xi[:, 3:7] = rng.normal(0, 1, (n, 4)) * rng.uniform(0.5, 2.0, (n, 1))   # not unit
    xi[:, 7:9] = rng.uniform(-2 * np.pi, 2 * np.pi, (n, 2))
    return xi


def test_a_row_has_the_same_bits_wherever_it_falls(prm):
    xi = states(2101, 5)   # 2101 x 512 B > 1 MiB: the full batch is streamed
    ref = D.mass_matrix_batch(prm, xi, threads=1).copy()
    # every start mod 4 and every length 1 .. 9: the row in each place of a group and of the tail
    for start in range(8):
        for n in range(1, 10):
            got = D.mass_matrix_batch(prm, xi[start:start + n], threads=1)
            assert np.array_equal(got, ref[start:start + n]), (start, n)
    # every row alone, and in each place of a tail of 3 (the padded group of four)
    alone = np.array([D.mass_matrix_batch(prm, xi[k:k + 1], threads=1)[0] for k in range(len(xi))])
    assert np.array_equal(alone, ref)
    for off in range(3):
        tails = np.array([D.mass_matrix_batch(prm, xi[k - off:k - off + 3], threads=1)[off]
                          for k in range(off, len(xi) - 3)])
        assert np.array_equal(tails, ref[off:len(xi) - 3]), off
    assert np.array_equal(D.mass_matrix_batch(prm, xi[::-1].copy(), threads=1), ref[::-1])
    # thread chunks (16-row aligned, so their tails fall inside groups) and out= (16-byte aligned)
    for t in (2, 3):
        assert np.array_equal(D.mass_matrix_batch(prm, xi, threads=t), ref), t
        assert np.array_equal(D.mass_matrix_batch(prm, xi[1:1000], threads=t), ref[1:1000]), t
    out = np.full((2101, 8, 8), np.nan)
    assert D.mass_matrix_batch(prm, xi, out=out, threads=1) is out and np.array_equal(out, ref)
    out2 = np.full((7, 8, 8), np.nan)
    D.mass_matrix_batch(prm, xi[3:10], out=out2, threads=1)
    assert np.array_equal(out2, ref[3:10])


def test_the_matrix_is_exactly_symmetric_with_its_constant_entries(prm):
    M = D.mass_matrix_batch(prm, states(103, 6))
    assert np.array_equal(M, M.transpose(0, 2, 1))
    d = prm.to_dict()
    total = sum(b["mass"] for b in d["bodies"])
    # m 1 in the linear block (the bodies' masses summed), and M[7, 7] = link 2's inertia
    # about joint 2's axis through the frame origin (parallel-axis theorem with its CoM)
    assert np.allclose(M[:, :3, :3], total * np.eye(3), rtol=1e-15, atol=0)
    b2 = d["bodies"][2]
    c = np.asarray(b2["com"])
    assert np.allclose(M[:, 7, 7], np.asarray(b2["inertia"])[2][2] + b2["mass"] * (c[0] ** 2 + c[1] ** 2),
                       rtol=1e-14, atol=0)


@pytest.mark.parametrize("where", [0, 1, 2, 3, 41, 42])   # each place of a group; 41, 42: the tail of 43
@pytest.mark.parametrize("kind", ["nan", "singular", "huge_angle"])
def test_an_unsound_row_inside_a_group_leaves_its_neighbours_alone(prm, where, kind):
    xi = states(43, 7)
    ref = D.mass_matrix_batch(prm, xi, threads=1).copy()
    bad = xi.copy()
    if kind == "nan":
        bad[where, 4] = np.nan
    elif kind == "singular":
        bad[where, 3:7] = 0.0
    else:
        bad[where, 8 if where % 2 else 7] = 2.5e5   # past the vector sine's range
    keep = np.arange(43) != where
    out = np.full((43, 8, 8), 42.0)
    if kind == "huge_angle":   # the single call computes it (libm's sine)
        D.mass_matrix_batch(prm, bad, out=out, threads=1)
        assert np.array_equal(out[where], D.mass_matrix(prm, bad[where]))
        assert np.abs(out[where] - ref[where]).max() > 1e-3   # it is another state's matrix
    else:
        match = f"row {where}: NaN or Inf" if kind == "nan" else f"row {where}:"
        with pytest.raises(ValueError, match=match) as e:
            D.mass_matrix_batch(prm, bad, out=out, threads=1)
        assert "\n" not in str(e.value)
        assert np.all(out[where] == 42.0)   # written nothing
    assert np.array_equal(out[keep], ref[keep])


def test_every_row_of_a_group_unsound(prm):
    xi = states(12, 8)
    ref = D.mass_matrix_batch(prm, xi, threads=1).copy()
    bad = xi.copy()
    bad[4:8, 7] = [3e5, -4e5, 1e6, 2e5]   # one whole group through the single call
    got = D.mass_matrix_batch(prm, bad, threads=1)
    assert np.array_equal(got[:4], ref[:4]) and np.array_equal(got[8:], ref[8:])
    for k in range(4, 8):
        assert np.array_equal(got[k], D.mass_matrix(prm, bad[k]))


def _vehicles():
    """The default vehicle, then vehicles with off-centre CoMs, other masses, products of
    inertia and DH rows with arbitrary twists, offsets and lengths (no zeros to lean on)."""
    rng = np.random.default_rng(23)
    base = params.default().to_dict()
    yield base
    for _trial in range(3):
        d = copy.deepcopy(base)
        for b in d["bodies"]:
            b["mass"] *= rng.uniform(0.5, 2.0)
            b["com"] = list(np.asarray(b["com"]) + rng.normal(scale=0.03, size=3))
            a = rng.normal(scale=0.3, size=(3, 3))
            inertia = np.asarray(b["inertia"]) + 0.2 * np.trace(np.asarray(b["inertia"])) / 3 * (a @ a.T)
            b["inertia"] = ((inertia + inertia.T) / 2).tolist()
        for row in d["dh"]:
            row["a"] = float(rng.normal(scale=0.05))
            row["d"] = float(row["d"] + rng.normal(scale=0.05))
            row["alpha"] = float(rng.uniform(-np.pi, np.pi))
            row["theta_offset"] = float(rng.uniform(-np.pi, np.pi))
        yield d


def test_matches_the_single_call_and_pinocchio_on_random_vehicles():
    pin = pytest.importorskip("pinocchio")
    del pin
    from helpers import pin_model

    for trial, d in enumerate(_vehicles()):
        p = params.Params.from_dict(d)
        model, data = pin_model.build(d)
        xi = states(61, 30 + trial)
        M = D.mass_matrix_batch(p, xi, threads=1)
        for k in range(61):
            single = D.mass_matrix(p, xi[k])
            scale = np.abs(single).max()
            # the batch's closed form against the single call's recursion: rounding only
            assert np.abs(M[k] - single).max() <= 1e-14 * scale, (trial, k)
            # the small joint entries on their own scale too (not drowned by the mass)
            joint = np.abs(single[3:, 3:]).max()
            assert np.abs(M[k, 3:, 3:] - single[3:, 3:]).max() <= 1e-13 * joint, (trial, k)
            ref = pin_model.mass_matrix_nu(model, data, xi[k])
            assert np.abs(M[k] - ref).max() <= 1e-12 * np.abs(ref).max(), (trial, k)
