"""The batch API on threads (``threads=``, aerohook._fastcall's worker pool): the rows
split over any number of threads give the one-thread batch bit for bit, the single
calls to rounding and Pinocchio (a model built from the parameter dict alone,
tests/helpers/pin_model.py) to 1e-12; the first bad row is named whatever chunk it falls
in; a bad ``threads`` is a one-line error that writes nothing; the workers really run,
survive a fork and serve two Python threads at once."""
from __future__ import annotations

import multiprocessing
import os
import threading

import numpy as np
import pytest

from aerohook import _fastcall
from aerohook import dynamics as D
from aerohook import params

# N large enough that every batch splits (over 2 x its smallest chunk for 3 threads) and
# not a multiple of the 16-row block, so chunk ends fall inside blocks too
N = 3 * max(D._MIN_ROWS.values()) + 7
COUNTS = (1, 2, 3, 5, 64)


@pytest.fixture(scope="module")
def prm():
    return params.default()


@pytest.fixture(scope="module")
def rows():
    rng = np.random.default_rng(41)
    xi = np.zeros((N, 9))
    xi[:, :3] = rng.normal(0, 2, (N, 3))
    xi[:, 3:7] = rng.normal(0, 1, (N, 4))
    xi[:, 7:9] = rng.uniform(-3, 3, (N, 2))
    xi[::97, 8] = rng.uniform(2e5, 3e5, xi[::97, 8].shape)   # past the vector sine: the single call's rows
    nu = rng.normal(0, 2, (N, 8))
    u = rng.normal(0, 5, (N, 8)) + [0, 0, 15, 0, 0, 0, 0, 0]
    return xi, nu, u


def all_four(p, xi, nu, u, **kw):
    return [D.aba_batch(p, xi, nu, u, **kw), D.rnea_batch(p, xi, nu, u, **kw), D.mass_matrix_batch(p, xi, **kw),
            D.frames_batch(p, xi, **kw)]


def test_any_thread_count_gives_the_one_thread_batch_bit_for_bit(prm, rows):
    xi, nu, u = rows
    ref = all_four(prm, xi, nu, u, threads=1)
    for t in COUNTS[1:] + (None, np.int64(2), 10**6):
        got = all_four(prm, xi, nu, u, threads=t)
        assert all(np.array_equal(g, r) for g, r in zip(got, ref)), t
    # the checked path (a dict, lists) runs the same chunks
    got = [D.aba_batch(prm.to_dict(), xi, nu, u, threads=3), D.frames_batch(prm, xi.tolist(), threads=2)]
    assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[3])
    # out= is filled in place by the threads
    out = np.full((N, 8, 8), np.nan)
    assert D.mass_matrix_batch(prm, xi, out=out, threads=2) is out and np.array_equal(out, ref[2])


def test_threaded_rows_equal_the_single_calls(prm, rows):
    xi, nu, u = rows
    acc, tau, M, T = all_four(prm, xi, nu, u, threads=3)
    ks = np.r_[0:20, N // 3 - 10:N // 3 + 10, N - 20:N]   # both sides of the chunk boundaries
    single = [np.array([f(k) for k in ks]) for f in (lambda k: D.aba(prm, xi[k], nu[k], u[k]),
                                                    lambda k: D.rnea(prm, xi[k], nu[k], u[k]),
                                                    lambda k: D.mass_matrix(prm, xi[k]),
                                                    lambda k: D.frames(prm, xi[k]))]
    for got, want in zip((acc[ks], tau[ks], M[ks], T[ks]), single):
        scale = np.maximum(1.0, np.abs(want).reshape(len(ks), -1).max(axis=1))
        err = np.abs(got - want).reshape(len(ks), -1).max(axis=1)
        assert np.all(err <= 1e-12 * scale)   # vectorised with FMA: rounding only
    assert np.allclose(D.rnea_batch(prm, xi, nu, acc, threads=2), u, rtol=0, atol=1e-8)


def test_threaded_batches_match_pinocchio(prm, rows):
    pin = pytest.importorskip("pinocchio")
    from helpers import pin_model

    xi, nu, u = rows
    model, data = pin_model.build(prm.to_dict())
    hook = model.getFrameId("hook")
    acc, tau, M, T = all_four(prm, xi, nu, u, threads=2)
    for k in range(0, N, 37):
        want = pin_model.aba(model, data, xi[k], nu[k], u[k])
        assert np.max(np.abs(acc[k] - want)) <= 1e-12 * max(1.0, np.max(np.abs(want)))
        want = pin_model.rnea(model, data, xi[k], nu[k], u[k])
        assert np.max(np.abs(tau[k] - want)) <= 1e-12 * max(1.0, np.max(np.abs(want)))
        want = pin_model.mass_matrix_nu(model, data, xi[k])
        assert np.max(np.abs(M[k] - want)) <= 1e-12 * np.max(np.abs(want))
        q, _v = pin_model.to_pin(xi[k], nu[k])
        pin.framesForwardKinematics(model, data, q)
        want = np.array([data.oMi[f + 1].homogeneous for f in range(3)] + [data.oMf[hook].homogeneous])
        assert np.max(np.abs(T[k] - want)) <= 1e-12 * max(1.0, np.max(np.abs(xi[k, :3])))


def test_the_first_bad_row_is_named_whatever_chunk_it_is_in(prm, rows):
    xi, nu, u = rows
    ref = D.aba_batch(prm, xi, nu, u, threads=1)
    for bad_rows in ((N - 3,), (N // 2, N - 3), (5, N // 2)):
        bad = xi.copy()
        bad[list(bad_rows), 2] = np.nan
        for t in (1, 2, 3):
            with pytest.raises(ValueError, match=f"row {bad_rows[0]}: NaN or Inf") as e:
                D.aba_batch(prm, bad, nu, u, threads=t)
            assert "\n" not in str(e.value)
            with pytest.raises(ValueError, match=f"row {bad_rows[0]}:"):
                D.frames_batch(prm, bad, threads=t)
    # the good rows of a refused batch still come out as usual
    out = np.zeros((N, 8))
    bad = xi.copy()
    bad[N - 3, 2] = np.nan
    with pytest.raises(ValueError):
        D.aba_batch(prm, bad, nu, u, out=out, threads=2)
    keep = np.arange(N) != N - 3
    assert np.array_equal(out[keep], ref[keep]) and np.all(out[N - 3] == 0.0)


@pytest.mark.parametrize("bad, exc, match", [(0, ValueError, "threads must be >= 1"),
                                             (-2, ValueError, "threads must be >= 1"),
                                             (1.5, TypeError, "threads must be a positive int"),
                                             ("2", TypeError, "threads must be a positive int"),
                                             (True, TypeError, "threads must be a positive int")])
def test_a_bad_thread_count_is_a_one_line_error_and_writes_nothing(prm, rows, bad, exc, match):
    xi, nu, u = rows
    for call, shape in ((lambda o: D.aba_batch(prm, xi, nu, u, out=o, threads=bad), (N, 8)),
                        (lambda o: D.mass_matrix_batch(prm, xi, out=o, threads=bad), (N, 8, 8)),
                        (lambda o: D.frames_batch(prm.to_dict(), xi, out=o, threads=bad), (N, 4, 4, 4))):
        out = np.full(shape, -7.0)
        with pytest.raises(exc, match=match) as e:
            call(out)
        assert "\n" not in str(e.value) and np.all(out == -7.0)
    with pytest.raises(TypeError):   # the single calls take no threads
        D.aba(prm, xi[0], nu[0], u[0], threads=2)


def test_the_workers_are_real_threads_and_small_batches_stay_home(prm, rows):
    xi, nu, u = rows
    assert _fastcall.usable_cores() == len(os.sched_getaffinity(0))

    def tasks() -> int:
        return len(os.listdir("/proc/self/task"))

    small = D._MIN_ROWS["aba_batch"]   # under 2 chunks' worth: the calling thread alone
    fresh = multiprocessing.get_context("fork").Pool(1)   # a process whose pool has never started
    try:
        before, after_small, after_big = fresh.apply(_count_tasks, (xi[:small], nu[:small], u[:small], xi, nu, u))
    finally:
        fresh.terminate()
    assert after_small == before and after_big == before + 2   # threads=3: the caller and 2 workers
    assert tasks() >= 1


def _count_tasks(xs, vs, us, xb, vb, ub):
    prm = params.default()

    def n() -> int:
        return len(os.listdir("/proc/self/task"))

    before = n()
    D.aba_batch(prm, xs, vs, us, threads=3)
    small = n()
    D.aba_batch(prm, xb, vb, ub, threads=3)
    return before, small, n()


def _forked_batch(xi, nu, u):
    return D.aba_batch(params.default(), xi, nu, u, threads=2)


def test_a_forked_child_starts_its_own_workers(prm, rows):
    xi, nu, u = rows
    ref = D.aba_batch(prm, xi, nu, u, threads=2)   # the parent's workers exist before the fork
    with multiprocessing.get_context("fork").Pool(1) as pool:
        got = pool.apply(_forked_batch, (xi, nu, u))
    assert np.array_equal(got, ref)


def test_two_python_threads_share_the_workers(prm, rows):
    xi, nu, u = rows
    ref = all_four(prm, xi, nu, u, threads=1)
    got: list = [None] * 4
    errors: list = []

    def work(i: int) -> None:
        try:
            for _ in range(3):
                got[i] = all_four(prm, xi, nu, u, threads=2 + i % 2)
        except Exception as e:   # pragma: no cover - reported below
            errors.append(e)

    ts = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert not errors
    assert all(np.array_equal(a, b) for g in got for a, b in zip(g, ref))
