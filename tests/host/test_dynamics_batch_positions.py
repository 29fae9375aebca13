"""aba_batch rows do not depend on where they fall: on x86-64 GCC every row goes through
one four-state vector kernel (ah_dyn_vec_aba.h), whether it sits in a full group, in the
last n mod 4 rows (a padded group), in a group with an unsound row, or at either side of a
thread chunk's boundary, so a state's row is the same bit for bit in all of them. Rows the
vector kernel refuses (NaN, a singular quaternion, an angle past the vector sine's range)
are the single call's own, and their neighbours in the group are unaffected. Elsewhere the
block path gives the same guarantees."""
from __future__ import annotations

import numpy as np
import pytest

from aerohook import dynamics as D
from aerohook import params


@pytest.fixture(scope="module")
def prm():
    return params.default()


def states(n: int, seed: int):
    """n states: positions, quaternions (not unit), joint angles, rates and inputs drawn at once"""
    z = np.random.default_rng(seed).normal(size=(n, 25))
    return (z[:, :9] * [2, 2, 2, 1, 1, 1, 1, 1.5, 1.5], z[:, 9:17] * 2,
            z[:, 17:] * 5 + [0, 0, 15, 0, 0, 0, 0, 0])


def test_a_row_is_the_same_bits_in_every_position_and_batch_length(prm):
    xi, nu, u = states(6, 1)                         # the probes
    fx, fv, fu = states(40, 2)                       # filler rows around them
    alone = np.array([D.aba_batch(prm, xi[k:k + 1], nu[k:k + 1], u[k:k + 1])[0] for k in range(6)])
    seen = set()
    for before in range(0, 21):                      # every lane of a group and of a 16-row block
        for after in (0, 1, 2, 3, 7):                # the probes in full groups or in the padded tail
            X = np.concatenate([fx[:before], xi, fx[before:before + after]])
            V = np.concatenate([fv[:before], nu, fv[before:before + after]])
            U = np.concatenate([fu[:before], u, fu[before:before + after]])
            got = D.aba_batch(prm, X, V, U, threads=1)[before:before + 6]
            assert np.array_equal(got, alone), (before, after)
            seen.update(((before + k) % 4, len(X) - (before + k) <= len(X) % 4) for k in range(6))
    assert seen == {(lane, False) for lane in range(4)} | {(lane, True) for lane in range(3)}
    # and rows agree with the single calls to rounding
    single = np.array([D.aba(prm, xi[k], nu[k], u[k]) for k in range(6)])
    assert np.all(np.abs(alone - single) <= 1e-12 * np.maximum(1.0, np.abs(single).max(axis=1))[:, None])


def test_rows_are_the_same_bits_across_thread_chunks(prm):
    n = 3 * D._MIN_ROWS["aba_batch"] + 5            # splits on 2 and 3 threads, chunk ends mid-group
    xi, nu, u = states(n, 3)
    ref = D.aba_batch(prm, xi, nu, u, threads=1)
    for t in (2, 3, 5):
        assert np.array_equal(D.aba_batch(prm, xi, nu, u, threads=t), ref), t
    for k in range(0, n, 97):                        # each row as a batch of its own: the tail path
        assert np.array_equal(D.aba_batch(prm, xi[k:k + 1], nu[k:k + 1], u[k:k + 1])[0], ref[k]), k


@pytest.mark.parametrize("lane", [0, 1, 2, 3])
def test_a_bad_row_inside_a_group_leaves_its_neighbours_alone(prm, lane):
    n = 12
    xi, nu, u = states(n, 4)
    ref = D.aba_batch(prm, xi, nu, u, threads=1)
    nan_row, zero_q, huge = 4 + lane, (4 + lane + 1) % 4 + 4, 8 + lane   # two in one group, one in the next
    bad = xi.copy()
    bad[nan_row, 1] = np.nan
    bad[zero_q, 3:7] = 0.0                           # singular quaternion (refused by the single call too)
    bad[huge, 8] = 2.5e5                             # past the vector sine: the single call's libm sine
    out = np.full((n, 8), -7.0)
    with pytest.raises(ValueError, match=f"row {min(nan_row, zero_q)}:"):
        D.aba_batch(prm, bad, nu, u, out=out, threads=1)
    good = np.setdiff1d(np.arange(n), [nan_row, zero_q, huge])
    assert np.array_equal(out[good], ref[good])      # the rest of both groups: the same bits
    assert np.all(out[nan_row] == -7.0) and np.all(out[zero_q] == -7.0)   # refused rows: untouched
    assert np.array_equal(out[huge], D.aba(prm, bad[huge], nu[huge], u[huge]))
    # the huge-angle row is the single call's whatever its neighbours
    fine = xi.copy()
    fine[huge, 8] = 2.5e5
    got = D.aba_batch(prm, fine, nu, u, threads=1)
    assert np.array_equal(got[huge], out[huge]) and np.array_equal(np.delete(got, huge, 0), np.delete(ref, huge, 0))
