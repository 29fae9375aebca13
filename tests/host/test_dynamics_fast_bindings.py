"""The per-call fast path of aerohook.dynamics (aerohook._fastcall) and the batch API
give the checked path's numbers, fall back for inputs the fast path cannot take, and
keep its errors; frames() agrees with Pinocchio's forward kinematics on the model
built from the parameter dict alone (tests/helpers/pin_model.py)."""
from __future__ import annotations

import gc

import numpy as np
import pytest

from aerohook import dynamics as D
from aerohook import params
from aerohook.core.ffi import CoreError


@pytest.fixture(scope="module")
def prm():
    return params.default()


def states(n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    xi = np.zeros((n, 9))
    xi[:, :3] = rng.normal(0, 1, (n, 3))
    q = rng.normal(0, 1, (n, 4))
    xi[:, 3:7] = q / np.linalg.norm(q, axis=1, keepdims=True)
    xi[:, 7:9] = rng.uniform(-2, 2, (n, 2))
    return xi, rng.normal(0, 1, (n, 8)), rng.normal(0, 3, (n, 8)) + [0, 0, 15, 0, 0, 0, 0, 0]


def test_fast_path_equals_the_checked_path(prm):
    xi, nu, u = states(20)
    d = prm.to_dict()   # a dict never takes the fast path
    for k in range(20):
        a = D.aba(prm, xi[k], nu[k], u[k])
        assert np.array_equal(a, D.aba(d, xi[k], nu[k], u[k]))
        assert np.array_equal(D.rnea(prm, xi[k], nu[k], a), D.rnea(d, xi[k], nu[k], a))
        assert np.allclose(D.rnea(prm, xi[k], nu[k], a), u[k], atol=1e-9)   # inverse of the forward dynamics
        assert np.array_equal(D.mass_matrix(prm, xi[k]), D.mass_matrix(d, xi[k]))
        # an independent code path (ah_kinematics chains the DH transforms itself)
        assert np.allclose(D.frames(prm, xi[k]), D.kinematics(d, xi[k])["T_W"], rtol=0, atol=1e-14)


def test_inputs_the_fast_path_refuses_still_work(prm):
    xi, nu, u = states(1)
    ref = D.aba(prm, xi[0], nu[0], u[0])
    assert np.array_equal(D.aba(prm, list(xi[0]), tuple(nu[0]), u[0]), ref)
    wide = np.zeros((9, 2))
    wide[:, 0] = xi[0]
    assert np.array_equal(D.aba(prm, wide[:, 0], nu[0], u[0]), ref)      # a strided view
    assert np.allclose(D.aba(prm, xi[0].astype(np.float32), nu[0], u[0]), ref, atol=1e-3)
    assert np.array_equal(D.aba(prm, xi[0].astype(">f8"), nu[0], u[0]), ref)   # byte-swapped: converted
    out = D.aba(prm, xi[0], nu[0], u[0])
    out[:] = 0.0   # results are fresh arrays, not a shared buffer
    assert np.array_equal(D.aba(prm, xi[0], nu[0], u[0]), ref)


def test_errors_are_the_checked_paths(prm):
    xi, nu, u = states(1)
    with pytest.raises(ValueError, match=r"xi must have shape \(9,\)"):
        D.aba(prm, xi[0][:8], nu[0], u[0])
    with pytest.raises(ValueError, match="nu_dot"):
        D.rnea(prm, xi[0], nu[0], np.zeros(7))
    bad = xi[0].copy()
    bad[7] = np.nan
    for call in (lambda: D.aba(prm, bad, nu[0], u[0]), lambda: D.mass_matrix(prm, bad), lambda: D.frames(prm, bad)):
        with pytest.raises(CoreError, match="NaN"):
            call()


def test_the_model_cache_follows_the_params_lifetime():
    import weakref

    from aerohook import _fastcall

    gc.collect()
    before = _fastcall.count()
    p = params.default()
    xi, nu, u = states(1)
    ref = D.aba(p, xi[0], nu[0], u[0])       # the first call registers p's model
    full = before == _fastcall.capacity()    # other tests' live Params may fill it: then one is evicted
    assert _fastcall.registered(p) and _fastcall.count() == min(before + 1, _fastcall.capacity())
    assert np.array_equal(D.aba(p, xi[0], nu[0], u[0]), ref)
    alive = weakref.ref(p)
    del p
    gc.collect()
    assert alive() is None                   # the registry does not keep the Params alive
    assert _fastcall.count() == before - full  # and drops its model with it


def test_the_registry_evicts_only_when_full():
    from aerohook import _fastcall

    gc.collect()
    cap = _fastcall.capacity()
    xi, nu, u = states(1)
    keep = []
    for _ in range(cap + 2):                 # more live Params than slots
        keep.append(params.default())
        D.aba(keep[-1], xi[0], nu[0], u[0])
        assert _fastcall.registered(keep[-1])
    assert _fastcall.count() == cap
    ref = D.aba(keep[0], xi[0], nu[0], u[0])  # an evicted Params is registered again and still correct
    assert _fastcall.registered(keep[0]) and np.array_equal(ref, D.aba(params.default(), xi[0], nu[0], u[0]))


def test_out_fills_the_given_array(prm):
    xi, nu, u = states(1)
    out = np.full(8, np.nan)
    assert D.aba(prm, xi[0], nu[0], u[0], out=out) is out
    assert np.array_equal(out, D.aba(prm, xi[0], nu[0], u[0]))
    T = np.empty((4, 4, 4))
    assert D.frames(prm, xi[0], out=T) is T and np.array_equal(T, D.frames(prm, xi[0]))
    M = np.empty((8, 8))
    assert D.mass_matrix(prm, xi[0], out=M) is M and np.array_equal(M, D.mass_matrix(prm, xi[0]))
    with pytest.raises(ValueError, match=r"shape \(8,\)"):
        D.aba(prm, xi[0], nu[0], u[0], out=np.empty(9))
    with pytest.raises(TypeError, match="float64"):
        D.frames(prm, xi[0], out=np.empty((4, 4, 4), dtype=np.float32))
    with pytest.raises(TypeError):
        D.frames(prm, xi[0], bogus=1)


def same(a, b) -> bool:
    """Equal to rounding: the batch runs the single call's kernel vectorised (with FMA)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and float(np.max(np.abs(a - b))) <= 1e-12 * max(1.0, float(np.max(np.abs(b))))


def test_batch_equals_single_calls_and_names_a_bad_row(prm):
    xi, nu, u = states(50, seed=3)
    a = D.aba_batch(prm, xi, nu, u)
    assert a.shape == (50, 8)
    assert same(a, np.array([D.aba(prm, xi[k], nu[k], u[k]) for k in range(50)]))
    assert same(D.rnea_batch(prm, xi, nu, a), np.array([D.rnea(prm, xi[k], nu[k], a[k]) for k in range(50)]))
    m = D.mass_matrix_batch(prm, xi)
    assert m.shape == (50, 8, 8) and same(m[17], D.mass_matrix(prm, xi[17]))
    assert D.aba_batch(prm, xi[:0], nu[:0], u[:0]).shape == (0, 8)
    xi[31, 2] = np.inf
    with pytest.raises(CoreError, match="row 31"):
        D.aba_batch(prm, xi, nu, u)
    with pytest.raises(ValueError, match="same N"):
        D.aba_batch(prm, xi[:3], nu[:4], u[:3])
    with pytest.raises(ValueError, match=r"\(N, 9\)"):
        D.mass_matrix_batch(prm, xi[0])


def test_frames_match_pinocchio_forward_kinematics(prm):
    pin = pytest.importorskip("pinocchio")
    from helpers import pin_model

    model, data = pin_model.build(prm.to_dict())
    hook = model.getFrameId("hook")
    xi, nu, _ = states(10, seed=7)
    for k in range(10):
        q, _v = pin_model.to_pin(xi[k], nu[k])
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        T = D.frames(prm, xi[k])
        for f in range(3):   # {B}, {L1}, {L2}: pinocchio joints 1..3
            assert np.allclose(T[f], data.oMi[f + 1].homogeneous, atol=1e-12)
        assert np.allclose(T[3], data.oMf[hook].homogeneous, atol=1e-12)


def test_estimator_fast_steps_equal_the_checked_path(monkeypatch):
    import aerohook.estimator as E

    fast, checked = E.Estimator(), E.Estimator()
    rng = np.random.default_rng(5)
    for k in range(60):
        g, a = rng.normal(0, 0.05, 3), rng.normal(0, 0.2, 3) + [0, 0, 9.8]
        r_fast = fast.predict(g, a, 0.002)
        with monkeypatch.context() as m:
            m.setattr(E, "_est2", None)
            r_checked = checked.predict(g, a, 0.002)
        assert r_fast == r_checked
        if k % 15 == 14:
            p, q = rng.normal(0, 0.01, 3), np.array([1.0, 0.0, 0.0, 0.0])
            with monkeypatch.context() as m:
                m.setattr(E, "_est2", None)
                ok_checked = checked.update_camera(p, q)
            assert fast.update_camera(p, q) == ok_checked
    assert np.array_equal(fast.x, checked.x) and np.array_equal(fast.P, checked.P)
    assert not fast.predict(np.array([np.nan, 0, 0]), np.zeros(3), 0.002)   # refused as before, not raised
    with pytest.raises(ValueError, match="gyro_B"):
        fast.predict(np.zeros(2), np.zeros(3), 0.002)


def test_fast_functions_behave_like_module_functions():
    import inspect
    import pickle

    assert pickle.loads(pickle.dumps(D.aba)) is D.aba          # by reference, like a def
    assert D.frames_batch.__name__ == "frames_batch" and D.frames.__module__ == "aerohook.dynamics"
    assert "Forward dynamics" in D.aba.__doc__
    assert list(inspect.signature(D.rnea).parameters) == ["params", "xi", "nu", "nu_dot", "out"]
