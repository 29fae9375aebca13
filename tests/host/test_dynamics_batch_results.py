"""The arrays the batch API returns (aerohook._fastcall's result pool, _fastcall_out.c):
a large result lives in a block that is reused once every array using it is gone, so
the tests check what a user relies on: two results never share memory, a result
survives later calls, a view keeps its block alive, a reused block holds the new
values only, the pool stays bounded, and two Python threads get independent results.
Also the store paths of the batch (streaming stores past 1 MiB, the frames' constant
rows, the mass matrix's mirrored lower triangle) against the single calls and against
the same rows in small batches (bit for bit: the same kernel, other stores)."""
from __future__ import annotations

import pickle
import threading

import numpy as np
import pytest

from aerohook import _fastcall
from aerohook import dynamics as D
from aerohook import params


@pytest.fixture(scope="module")
def prm():
    p = params.default()
    D.frames(p, np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]))   # registers p: later calls take the fast path
    return p


def states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    xi = np.zeros((n, 9))
    xi[:, :3] = rng.normal(0, 2, (n, 3))
    xi[:, 3:7] = rng.normal(0, 1, (n, 4))
    xi[:, 7:9] = rng.uniform(-3, 3, (n, 2))
    return xi, rng.normal(0, 2, (n, 8)), rng.normal(0, 5, (n, 8)) + [0, 0, 15, 0, 0, 0, 0, 0]


@pytest.fixture()
def pooled():
    """every batch result through the pool (also the small ones of these tests), emptied before and after"""
    old = _fastcall.out_pool_min(1)
    _fastcall.out_pool_clear()
    yield
    _fastcall.out_pool_clear()
    _fastcall.out_pool_min(old)


def singles(prm, xi) -> np.ndarray:
    return np.array([D.mass_matrix(prm, x) for x in xi])


def test_two_results_do_not_alias_and_a_result_survives_the_next_calls(prm, pooled):
    xa, _, _ = states(200, 1)
    xb, _, _ = states(200, 2)
    a = D.mass_matrix_batch(prm, xa)
    keep = a.copy()
    b = D.mass_matrix_batch(prm, xb)
    assert isinstance(a.base, type(b.base)) and a.base is not None   # both from the pool
    assert not np.shares_memory(a, b)
    for _ in range(3):                                                  # more calls, blocks freed and reused
        D.mass_matrix_batch(prm, xb)
    assert np.array_equal(a, keep)
    np.testing.assert_allclose(a, singles(prm, xa), rtol=0, atol=1e-12)
    np.testing.assert_allclose(b, singles(prm, xb), rtol=0, atol=1e-12)
    a[0, 0, 0] = -1.0                                                   # writeable, and only a changes
    assert b[0, 0, 0] != -1.0 and a.flags.c_contiguous and a.dtype == np.float64 and a.shape == (200, 8, 8)


def test_a_freed_block_is_reused_and_holds_only_the_new_values(prm, pooled):
    xa, _, _ = states(300, 3)
    xb, _, _ = states(300, 4)
    a = D.frames_batch(prm, xa)
    a.fill(np.nan)                                                      # stale values a reuse must not show
    addr = a.ctypes.data
    del a
    blocks, nbytes, hits0, _ = _fastcall.out_pool()
    assert blocks == 1 and nbytes >= 300 * 64 * 8
    b = D.frames_batch(prm, xb)
    assert b.ctypes.data == addr and _fastcall.out_pool()[2] == hits0 + 1
    ref = np.array([D.frames(prm, x) for x in xb])
    np.testing.assert_allclose(b, ref, rtol=0, atol=1e-12)
    assert np.array_equal(b[:, :, 3], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (300, 4, 4)))


def test_a_view_keeps_its_block_alive(prm, pooled):
    xa, nu, u = states(500, 5)
    a = D.aba_batch(prm, xa, nu, u)
    view, keep = a[100:], a[100:].copy()
    del a
    assert _fastcall.out_pool()[0] == 0                                 # not back in the pool: the view holds it
    b = D.aba_batch(prm, *states(500, 6))
    assert not np.shares_memory(view, b) and np.array_equal(view, keep)
    del view
    assert _fastcall.out_pool()[0] == 1


def test_results_pickle_and_the_pool_stays_bounded(prm, pooled):
    xi, _, _ = states(64, 7)
    m = D.mass_matrix_batch(prm, xi)
    back = pickle.loads(pickle.dumps(m))
    assert np.array_equal(back, m) and not np.shares_memory(back, m)
    results = [D.mass_matrix_batch(prm, states(64 * (k + 1), k)[0]) for k in range(12)]
    last = results[-1].ctypes.data
    while results:                                                       # 12 blocks come back, oldest first
        results.pop(0)
    blocks, nbytes, _, _ = _fastcall.out_pool()
    assert 1 <= blocks <= 8 and nbytes <= 64 * 1024 * 1024
    # the most recently kept block stays (the older ones made room): the repeated call finds it
    assert D.mass_matrix_batch(prm, states(64 * 12, 99)[0]).ctypes.data == last
    _fastcall.out_pool_clear()
    assert _fastcall.out_pool()[:2] == (0, 0)
    with pytest.raises(ValueError):
        _fastcall.out_pool_min(0)


def test_small_results_use_numpys_allocator_by_default(prm):
    xi, nu, u = states(10, 8)
    assert D.aba_batch(prm, xi, nu, u).base is None                     # 640 bytes: below the pool's minimum
    assert D.aba_batch(prm, *states(4000, 9)).base is not None          # 256 KB: pooled


def test_two_python_threads_get_independent_results(prm, pooled):
    inputs = [states(400, 20 + k)[0] for k in range(2)]
    refs = [D.mass_matrix_batch(prm, x, threads=1).copy() for x in inputs]
    errors: list[str] = []

    def work(k: int) -> None:
        got = []
        for _ in range(30):
            got.append(D.mass_matrix_batch(prm, inputs[k], threads=1))
            if len(got) > 3:
                got.pop(0)                                               # free blocks while the other thread runs
            if not all(np.array_equal(g, refs[k]) for g in got):
                errors.append(f"thread {k}")
                return

    ts = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert not errors


@pytest.mark.parametrize("fn", ["mass_matrix_batch", "frames_batch"])
def test_streamed_output_equals_small_batches_and_single_calls(prm, fn):
    n = 2500                                                             # 1.28 MB out: streaming stores
    xi, _, _ = states(n, 11)
    xi[7, 8] = 2.5e5                                                     # a row the single call computes
    big = getattr(D, fn)(prm, xi, threads=1)
    small = np.concatenate([getattr(D, fn)(prm, xi[k:k + 500], threads=1) for k in range(0, n, 500)])
    assert np.array_equal(big, small)
    single = getattr(D, fn.replace("_batch", ""))
    ref = np.array([single(prm, x) for x in xi[::7]])
    np.testing.assert_allclose(big[::7], ref, rtol=0, atol=1e-11)
    if fn == "mass_matrix_batch":
        assert np.array_equal(big, big.transpose(0, 2, 1))               # exactly symmetric
    else:
        assert np.array_equal(big[:, :, 3], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (n, 4, 4)))


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("shift", [0, 1, 2, 6])
def test_streamed_frames_into_any_alignment_equal_small_batches(prm, threads, shift):
    # 4103 rows (2.1 MB, over 1 MiB per thread's chunk too): the rows go out through an L1
    # scratch with streaming stores where the array is 16-byte aligned (shift 0, 2, 6 doubles:
    # a line boundary, 16 and 48 bytes past one) and with plain stores where it is not
    # (shift 1); huge angles in the first group, mid-batch and in the 3-row tail send those
    # groups through the block path and the single call
    n = 4103
    xi, _, _ = states(n, 12)
    for k in (1, 2001, n - 2):
        xi[k, 7] = -3.0e5
    buf = np.full(n * 64 + 8, np.nan)
    out = buf[shift:shift + n * 64].reshape(n, 4, 4, 4)
    got = D.frames_batch(prm, xi, out=out, threads=threads)
    assert got is out and np.shares_memory(out, buf)
    assert out.ctypes.data % 16 == (8 if shift == 1 else 0)
    small = np.concatenate([D.frames_batch(prm, xi[k:k + 300], threads=1) for k in range(0, n, 300)])
    assert np.array_equal(out, small)                                    # bit for bit, every row
    assert np.isnan(buf[:shift]).all() and np.isnan(buf[shift + n * 64:]).all()   # nothing outside out
    ref = np.array([D.frames(prm, x) for x in xi[[0, 1, 2, 3, 2001, 2002, n - 3, n - 2, n - 1]]])
    np.testing.assert_allclose(out[[0, 1, 2, 3, 2001, 2002, n - 3, n - 2, n - 1]], ref, rtol=0, atol=1e-11)
    assert np.array_equal(D.frames_batch(prm, xi, threads=threads), small)   # the returned (pooled) array too
