"""The scaled unscented transform in C (ah_ut.c, eqs 5.7-5.12) against filterpy's
MerweScaledSigmaPoints + unscented_transform (test-only reference)."""
from __future__ import annotations

import numpy as np
import pytest
from filterpy.kalman import MerweScaledSigmaPoints, unscented_transform

from aerohook.estimator import ut_sigma_points, ut_transform, ut_weights


def _random_cov(rng: np.random.Generator, n: int) -> np.ndarray:
    a = rng.normal(size=(n, n))
    return a @ a.T / n + 0.1 * np.eye(n)


FUNCS = {
    "polar": lambda x: np.array([np.hypot(x[0], x[1]), np.arctan2(x[1], x[0])]),
    "cubic": lambda x: np.array([x[0] ** 3 - x[1], np.sin(x[2]) * x[0], np.exp(0.3 * x[1])]),
    "quadratic_form": lambda x: np.array([x @ x, x[0] * x[-1]]),
}


@pytest.mark.parametrize("alpha,beta,kappa", [(1.0, 2.0, 0.0), (0.5, 2.0, 1.0), (1e-3, 2.0, 0.0), (0.8, 0.0, -1.0)])
@pytest.mark.parametrize("n", [3, 7, 19])
@pytest.mark.parametrize("fname", sorted(FUNCS))
def test_ut_matches_filterpy(n: int, alpha: float, beta: float, kappa: float, fname: str) -> None:
    rng = np.random.default_rng(n * 1000 + int(alpha * 100) + len(fname))
    x = rng.normal(size=n) + np.r_[2.0, np.zeros(n - 1)]
    P = _random_cov(rng, n)
    fn = FUNCS[fname]
    pts = MerweScaledSigmaPoints(n, alpha=alpha, beta=beta, kappa=kappa)
    sig_ref = pts.sigma_points(x, P)
    np.testing.assert_allclose(ut_sigma_points(x, P, alpha, beta, kappa), sig_ref, rtol=0, atol=1e-12)
    wm, wc = ut_weights(n, alpha, beta, kappa)
    np.testing.assert_allclose(wm, pts.Wm, rtol=1e-13, atol=0)
    np.testing.assert_allclose(wc, pts.Wc, rtol=1e-13, atol=0)
    Y = np.array([fn(s) for s in sig_ref])
    m_ref, P_ref = unscented_transform(Y, pts.Wm, pts.Wc)
    m, Pyy = ut_transform(fn, x, P, alpha, beta, kappa)
    # tiny alpha gives weights ~1e6: compare relative to the size of the summed terms
    scale = max(1.0, float(np.abs(pts.Wc).max() * np.abs(Y).max() ** 2))
    np.testing.assert_allclose(m, m_ref, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(Pyy, P_ref, rtol=0, atol=1e-12 * scale)


def test_linear_map_is_exact() -> None:
    """For y = A x + b the UT gives A x + b and A P A^T exactly (eq 5.7 by construction)."""
    rng = np.random.default_rng(5)
    n = 19
    A = rng.normal(size=(4, n))
    b = rng.normal(size=4)
    x = rng.normal(size=n)
    P = _random_cov(rng, n)
    m, Pyy = ut_transform(lambda s: A @ s + b, x, P)
    np.testing.assert_allclose(m, A @ x + b, atol=1e-12)
    np.testing.assert_allclose(Pyy, A @ P @ A.T, atol=1e-12)


def test_bad_input_is_refused() -> None:
    with pytest.raises(ValueError):
        ut_weights(0)
    with pytest.raises(ValueError):
        ut_weights(3, alpha=0.0)
    with pytest.raises(ValueError):
        ut_sigma_points(np.zeros(3), -np.eye(3))
