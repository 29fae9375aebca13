"""The batch API of aerohook.dynamics (one C call over N states, ah_dyn_batch.c) and the
estimator's row replay give what N single calls give, agree with Pinocchio's
framesForwardKinematics on a model built from the parameter dict alone
(tests/helpers/pin_model.py), and refuse bad input with a one-line ValueError / TypeError."""
from __future__ import annotations

import threading

import numpy as np
import pytest

from aerohook import dynamics as D
from aerohook import params
from aerohook.estimator import Estimator


@pytest.fixture(scope="module")
def prm():
    return params.default()


def states(n: int, seed: int):
    rng = np.random.default_rng(seed)
    xi = np.zeros((n, 9))
    xi[:, :3] = rng.normal(0, 2, (n, 3))
    xi[:, 3:7] = rng.normal(0, 1, (n, 4))          # not unit: both paths normalize
    xi[:, 7:9] = rng.uniform(-3, 3, (n, 2))
    nu = rng.normal(0, 2, (n, 8))
    u = rng.normal(0, 5, (n, 8)) + [0, 0, 15, 0, 0, 0, 0, 0]
    return xi, nu, u


def close(a, b, rtol: float = 1e-12) -> bool:
    """Row for row, |a - b| <= rtol * max(1, max |b| of the row): the batch runs the single
    call's kernel vectorised with FMA, so it may differ by rounding (a few ulps)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        return False
    a2, b2 = a.reshape(len(b), -1), b.reshape(len(b), -1)
    scale = np.maximum(1.0, np.abs(b2).max(axis=1, initial=0.0))
    return bool(np.all(np.abs(a2 - b2) <= rtol * scale[:, None]))


@pytest.mark.parametrize("seed", [11, 12])
def test_each_batch_equals_its_single_calls(prm, seed):
    n = 300
    xi, nu, u = states(n, seed)
    acc = D.aba_batch(prm, xi, nu, u)
    assert acc.shape == (n, 8)
    assert close(acc, [D.aba(prm, xi[k], nu[k], u[k]) for k in range(n)])
    tau = D.rnea_batch(prm, xi, nu, acc)
    assert close(tau, [D.rnea(prm, xi[k], nu[k], acc[k]) for k in range(n)])
    assert np.allclose(tau, u, rtol=0, atol=1e-8)   # inverse dynamics undoes the forward dynamics
    M = D.mass_matrix_batch(prm, xi)
    assert M.shape == (n, 8, 8) and close(M, [D.mass_matrix(prm, xi[k]) for k in range(n)])
    T = D.frames_batch(prm, xi)
    assert T.shape == (n, 4, 4, 4) and close(T, [D.frames(prm, xi[k]) for k in range(n)])
    # a dict (no cached model, the checked path) gives the same rows
    assert close(D.aba_batch(prm.to_dict(), xi[:20], nu[:20], u[:20]), acc[:20])


def test_batch_out_and_empty_and_lists(prm):
    xi, nu, u = states(40, 3)
    out = np.full((40, 8), np.nan)
    assert D.aba_batch(prm, xi, nu, u, out=out) is out
    assert close(out, D.aba_batch(prm, xi, nu, u))
    T = np.empty((40, 4, 4, 4))
    assert D.frames_batch(prm, xi, out=T) is T and close(T, D.frames_batch(prm, xi))
    assert D.aba_batch(prm, xi[:0], nu[:0], u[:0]).shape == (0, 8)
    assert D.frames_batch(prm, xi[:0]).shape == (0, 4, 4, 4)
    assert close(D.mass_matrix_batch(prm, xi[:3].tolist()), D.mass_matrix_batch(prm, xi[:3]))


def test_batches_run_in_threads(prm):
    # the C loop runs without the GIL; two threads on one model still get their own rows
    xi, nu, u = states(2000, 5)
    ref = D.aba_batch(prm, xi, nu, u)
    got: list = [None, None]

    def work(i: int) -> None:
        got[i] = D.aba_batch(prm, xi, nu, u)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(np.array_equal(g, ref) for g in got)


def one_line_error(exc_type, call, match: str) -> None:
    with pytest.raises(exc_type, match=match) as e:
        call()
    assert "\n" not in str(e.value)


def test_bad_batch_input_is_a_one_line_error(prm):
    xi, nu, u = states(30, 4)
    one_line_error(ValueError, lambda: D.aba_batch(prm, xi[:, :8], nu, u), r"xi must have shape \(N, 9\)")
    one_line_error(ValueError, lambda: D.frames_batch(prm, xi[0]), r"\(N, 9\)")
    one_line_error(ValueError, lambda: D.rnea_batch(prm, xi, nu[:29], u), "same N")
    one_line_error(TypeError, lambda: D.aba_batch(prm, xi.astype(np.float32), nu, u), "float64")
    one_line_error(TypeError, lambda: D.mass_matrix_batch(prm, xi.astype(np.int64)), "float64")
    one_line_error(TypeError, lambda: D.frames_batch(prm, xi.astype(">f8")), "float64")   # not native order
    one_line_error(ValueError, lambda: D.aba_batch(prm, np.asfortranarray(xi), nu, u), "C-contiguous")
    wide = np.zeros((30, 18))
    wide[:, ::2] = xi
    one_line_error(ValueError, lambda: D.frames_batch(prm, wide[:, ::2]), "C-contiguous")
    one_line_error(TypeError, lambda: D.frames_batch(prm, [["a"] * 9]), "float64")
    one_line_error(ValueError, lambda: D.aba_batch(prm, xi, nu, u, out=np.empty((30, 9))), "out")
    for bad_value, col in ((np.nan, 2), (np.inf, 8)):
        bad = xi.copy()
        bad[17, col] = bad_value
        for call in (lambda: D.aba_batch(prm, bad, nu, u), lambda: D.rnea_batch(prm, bad, nu, u),
                     lambda: D.mass_matrix_batch(prm, bad), lambda: D.frames_batch(prm, bad)):
            one_line_error(ValueError, call, "row 17: NaN or Inf")
    zero_q = xi.copy()
    zero_q[4, 3:7] = 0.0
    one_line_error(ValueError, lambda: D.frames_batch(prm, zero_q), "row 4")
    # and the single calls keep their errors
    one_line_error(ValueError, lambda: D.frames(prm, bad[17]), "NaN or Inf")


def test_estimator_rows_equal_single_predicts():
    rng = np.random.default_rng(8)
    n = 120
    g = rng.normal(0, 0.05, (n, 3))
    a = rng.normal(0, 0.2, (n, 3)) + [0, 0, 9.8]
    g[37, 1] = np.nan                                # refused by both, the rest still runs
    rows, single = Estimator(), Estimator()
    ok = rows.predict_rows(g, a, 0.002)
    ref = [single.predict(g[k], a[k], 0.002) for k in range(n)]
    assert ok.dtype == bool and ok.tolist() == ref and not ok[37] and ok.sum() == n - 1
    assert close(rows.x, single.x) and close(rows.P, single.P) and rows.time == single.time
    one_line_error(ValueError, lambda: rows.predict_rows(g[:, :2], a, 0.002), r"\(N, 3\)")
    one_line_error(TypeError, lambda: rows.predict_rows(g.astype(np.float32), a, 0.002), "float64")
    one_line_error(ValueError, lambda: rows.predict_rows(np.asfortranarray(g), a, 0.002), "C-contiguous")


def test_frames_batch_matches_pinocchio_frames_forward_kinematics(prm):
    pin = pytest.importorskip("pinocchio")
    from helpers import pin_model

    model, data = pin_model.build(prm.to_dict())
    hook = model.getFrameId("hook")
    xi, nu, _ = states(25, 9)
    T = D.frames_batch(prm, xi)
    for k in range(25):
        q, _v = pin_model.to_pin(xi[k], nu[k])
        pin.framesForwardKinematics(model, data, q)
        for f in range(3):   # {B}, {L1}, {L2}: Pinocchio joints 1..3
            assert np.allclose(T[k, f], data.oMi[f + 1].homogeneous, rtol=0, atol=1e-12)
        assert np.allclose(T[k, 3], data.oMf[hook].homogeneous, rtol=0, atol=1e-12)


def _pin_states(rng: np.random.Generator, n: int):
    """Any attitude (quaternions not unit), joint angles far past the limits (some past
    the vector sine's range, which the single call then computes), gentle to violent rates."""
    xi = np.zeros((n, 9))
    xi[:, :3] = rng.uniform(-20, 20, (n, 3))
    xi[:, 3:7] = rng.normal(0, 1, (n, 4)) * rng.uniform(0.5, 2.0, (n, 1))
    xi[:, 7:9] = rng.uniform(-2 * np.pi, 2 * np.pi, (n, 2))
    xi[::17, 8] = rng.uniform(2e5, 3e5, xi[::17, 8].shape)
    xi[::13, 7] = np.round(rng.uniform(-1e4, 1e4, xi[::13, 7].shape)) * np.pi / 2  # near multiples of pi/2
    scale = 10.0 ** rng.uniform(-1, 1, (n, 1))
    nu = rng.normal(0, 1, (n, 8)) * scale * [5, 5, 5, 10, 10, 10, 20, 20]
    u = rng.normal(0, 1, (n, 8)) * [5, 5, 0, 0.5, 0.5, 0.5, 0.5, 0.5] + [0, 0, 30, 0, 0, 0, 0, 0]
    return xi, nu, u


def _rel(got: np.ndarray, want: np.ndarray) -> float:
    """Largest error relative to the reference's size per block (a_W, omega_dot, theta_ddot
    differ by orders of magnitude), with a floor of 1."""
    return max(np.linalg.norm(got[s] - want[s]) / max(np.linalg.norm(want[s]), 1.0)
               for s in (slice(0, 3), slice(3, 6), slice(6, 8)))


def test_batches_match_pinocchio_to_1e_12_for_random_vehicles():
    pin = pytest.importorskip("pinocchio")
    import copy

    from helpers import pin_model

    rng = np.random.default_rng(21)
    base = params.default().to_dict()
    for trial in range(3):
        d = copy.deepcopy(base)
        if trial:   # off-centre CoMs, other masses and DH rows than the default's zeros
            for b in d["bodies"]:
                b["mass"] *= rng.uniform(0.5, 2.0)
                b["com"] = list(np.asarray(b["com"]) + rng.normal(scale=0.03, size=3))
            for row in d["dh"]:
                row["a"] = float(rng.normal(scale=0.05))
                row["theta_offset"] = float(rng.uniform(-np.pi, np.pi))
        p = params.Params.from_dict(d)
        model, data = pin_model.build(d)
        hook = model.getFrameId("hook")
        xi, nu, u = _pin_states(rng, 120)
        acc, M, T = D.aba_batch(p, xi, nu, u), D.mass_matrix_batch(p, xi), D.frames_batch(p, xi)
        nd = rng.normal(scale=20.0, size=(120, 8))
        tau = D.rnea_batch(p, xi, nu, nd)
        for k in range(120):
            assert _rel(acc[k], pin_model.aba(model, data, xi[k], nu[k], u[k])) < 1e-12
            assert _rel(tau[k], pin_model.rnea(model, data, xi[k], nu[k], nd[k])) < 1e-12
            ref = pin_model.mass_matrix_nu(model, data, xi[k])
            assert np.max(np.abs(M[k] - ref)) <= 1e-12 * np.max(np.abs(ref))
            q, _v = pin_model.to_pin(xi[k], nu[k])
            pin.framesForwardKinematics(model, data, q)
            want = [data.oMi[f + 1].homogeneous for f in range(3)] + [data.oMf[hook].homogeneous]
            assert np.max(np.abs(T[k] - np.array(want))) <= 1e-12 * max(1.0, np.max(np.abs(xi[k, :3])))
