"""``aerohook bench bindings``: the Python per-call cost of ``aerohook.dynamics``
against Pinocchio's own Python bindings on the same model, and the batch API's
throughput against N single calls.

Each figure is the median over repeats of a batch of calls; ours and Pinocchio's
batches alternate inside every repeat and the ratio is taken per repeat, so a busy
machine slows both sides of a ratio alike. Pinocchio (``pin``) is a test-only
dependency; without it the Pinocchio columns are empty.

    aba     aerohook.dynamics.aba          pinocchio.aba
    rnea    aerohook.dynamics.rnea         pinocchio.rnea
    crba    aerohook.dynamics.mass_matrix  pinocchio.crba
    fk      aerohook.dynamics.frames       pinocchio.forwardKinematics

and the estimator's predict step against the same C call made through cffi with
pre-cast pointers (its binding overhead; Pinocchio has no estimator).
"""
from __future__ import annotations

import statistics
import time
from typing import Any, Callable

import numpy as np

__all__ = ["run", "format_result", "main"]


def _batch_ns(fn: Callable[[], Any], k: int) -> float:
    t0 = time.perf_counter_ns()
    for _ in range(k):
        fn()
    return (time.perf_counter_ns() - t0) / k


def _paired(a: Callable[[], Any], b: Callable[[], Any] | None, k: int, reps: int) -> tuple[float, float | None,
                                                                                        float | None]:
    """(median ns of a, median ns of b, median of the per-repeat ratios a / b)."""
    _batch_ns(a, max(1, k // 10))
    if b is not None:
        _batch_ns(b, max(1, k // 10))
    ta, tb, ratio = [], [], []
    for _ in range(reps):
        x = _batch_ns(a, k)
        ta.append(x)
        if b is not None:
            y = _batch_ns(b, k)
            tb.append(y)
            ratio.append(x / y)
    return (statistics.median(ta), statistics.median(tb) if tb else None,
            statistics.median(ratio) if ratio else None)


def run(reps: int = 15, calls: int = 500, batch_n: int = 1000) -> dict[str, Any]:
    from .. import dynamics
    from .. import params as _params
    from .dynamics import NU, U_B, XI, _pinocchio_model, _quat_matrix

    prm = _params.default()
    xi, nu, ub = XI.copy(), NU.copy(), U_B.copy()
    xi[3:7] /= np.linalg.norm(xi[3:7])
    nu_dot = dynamics.aba(prm, xi, nu, ub)
    try:
        pin, model, data = _pinocchio_model(prm.to_dict())
        version = pin.__version__
    except ImportError:
        pin = model = data = None
        version = None
    q_pin = np.concatenate([xi[:3], xi[4:7], xi[3:4], xi[7:9]])
    v_pin = np.concatenate([_quat_matrix(xi[3:7]).T @ nu[:3], nu[3:8]])
    ours = {
        "aba": lambda: dynamics.aba(prm, xi, nu, ub),
        "rnea": lambda: dynamics.rnea(prm, xi, nu, nu_dot),
        "crba": lambda: dynamics.mass_matrix(prm, xi),
        "fk": lambda: dynamics.frames(prm, xi),
    }
    theirs = {} if pin is None else {
        "aba": lambda: pin.aba(model, data, q_pin, v_pin, ub),
        "rnea": lambda: pin.rnea(model, data, q_pin, v_pin, nu_dot),
        "crba": lambda: pin.crba(model, data, q_pin),
        "fk": lambda: pin.forwardKinematics(model, data, q_pin),
    }
    rows = []
    for name, fn in ours.items():
        a, b, r = _paired(fn, theirs.get(name), calls, reps)
        rows.append({"function": name, "aerohook_ns": a, "pinocchio_ns": b, "ratio": r})

    # the estimator step: no Pinocchio counterpart; the reference is the same C call from Python
    # with every argument already a cffi pointer (no conversion at all): the difference is the
    # binding's own per-call cost
    from ..core.ffi import ffi, lib
    from ..estimator import Estimator

    est = Estimator(prm)
    gyro, accel = np.array([0.01, -0.02, 0.03]), np.array([0.1, 0.0, 9.8])
    pg, pa = ffi.cast("double *", ffi.from_buffer(gyro)), ffi.cast("double *", ffi.from_buffer(accel))
    e_c, p_c = est.c_state
    a, b, r = _paired(lambda: est.predict(gyro, accel, 0.002), lambda: lib.ah_est_predict(e_c, p_c, pg, pa, 0.002),
                      calls, reps)
    rows.append({"function": "est predict", "aerohook_ns": a, "pinocchio_ns": None, "ratio": None,
                 "raw_c_ns": b, "overhead_ns": a - b})

    # batch: N states through one call against N single calls (the same states)
    rng = np.random.default_rng(0)
    X = np.tile(xi, (batch_n, 1))
    X[:, 7:9] = rng.uniform(-1.5, 1.5, (batch_n, 2))
    V = np.tile(nu, (batch_n, 1)) + rng.normal(0.0, 0.1, (batch_n, 8))
    U = np.tile(ub, (batch_n, 1))
    rows_x, rows_v, rows_u = list(X), list(V), list(U)

    def singles() -> None:
        for x, v, u in zip(rows_x, rows_v, rows_u):
            dynamics.aba(prm, x, v, u)

    # ratio = (N single calls) / (one batch call): the throughput gain
    single_ns, batch_ns, batch_ratio = _paired(singles, lambda: dynamics.aba_batch(prm, X, V, U), 1,
                                               max(5, reps // 2))
    return {"rows": rows, "pinocchio": version, "reps": reps, "calls": calls, "batch_n": batch_n,
            "batch": {"n_single_calls_ns": single_ns, "batch_call_ns": batch_ns,
                      "throughput_ratio": batch_ratio, "batch_ns_per_state": batch_ns / batch_n,
                      "single_ns_per_state": single_ns / batch_n}}


def format_result(r: dict[str, Any]) -> str:
    lines = [f"Python bindings: median ns per call over {r['reps']} repeats of {r['calls']} calls "
             f"(ratio = aerohook / pinocchio {r['pinocchio'] or '(not installed)'}, median of per-repeat ratios)",
             f"{'function':10s} {'aerohook ns':>12s} {'pinocchio ns':>13s} {'ratio':>7s}", "-" * 46]
    for row in r["rows"]:
        if "raw_c_ns" in row:
            continue
        pin_ns = "-" if row["pinocchio_ns"] is None else f"{row['pinocchio_ns']:.0f}"
        ratio = "-" if row["ratio"] is None else f"{row['ratio']:.2f}"
        lines.append(f"{row['function']:10s} {row['aerohook_ns']:12.0f} {pin_ns:>13s} {ratio:>7s}")
    for row in r["rows"]:
        if "raw_c_ns" in row:
            lines.append(f"{row['function']}: {row['aerohook_ns']:.0f} ns per call, the bare cffi call "
                         f"{row['raw_c_ns']:.0f} ns: binding overhead {row['overhead_ns']:.0f} ns")
    b = r["batch"]
    lines.append(f"aba_batch over N={r['batch_n']}: {b['batch_ns_per_state']:.0f} ns per state vs "
                 f"{b['single_ns_per_state']:.0f} ns per single call: throughput x{b['throughput_ratio']:.1f}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m aerohook.bench.bindings", description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=15)
    ap.add_argument("--calls", type=int, default=500)
    ap.add_argument("--batch", type=int, default=1000)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    if a.reps < 1 or a.calls < 1 or a.batch < 1:
        ap.error("--reps, --calls and --batch must be >= 1")
    r = run(a.reps, a.calls, a.batch)
    if a.json:
        import json
        print(json.dumps(r, indent=2))
    else:
        print(format_result(r))
    return 0


if __name__ == "__main__":
    import sys
    sys.exit(main())
