"""``aerohook bench bindings``: the Python per-call cost of ``aerohook.dynamics`` and of
the estimator step against Pinocchio's own Python bindings on the same model, and the
batch API's throughput against N single calls.

How it measures (a shared 2-core machine is the normal case):

- Every figure is the median over repeats of a short run of calls. Ours and
  Pinocchio's runs alternate inside every repeat (which goes first alternates too) and
  the ratio is taken per repeat, so a busy machine slows both sides of a ratio alike.
- The clock is this thread's CPU time by default (``--clock cpu``): time the scheduler
  gives to other processes is not counted. ``--clock wall`` uses perf_counter.
- The load average is printed with the figures.

Like with like (the same model: Pinocchio's is built from the same parameter dict,
with the hook as an operational frame, and the run checks that both give the same
frames):

    aba        dynamics.aba(prm, xi, nu, u)          pinocchio.aba(model, data, q, v, tau)
    rnea       dynamics.rnea                         pinocchio.rnea
    crba       dynamics.mass_matrix                  pinocchio.crba
    fk         dynamics.frames(prm, xi) -> (4,4,4)   pinocchio.framesForwardKinematics(model, data, q)
               (the frames {B}, {L1}, {L2} and the hook: what framesForwardKinematics puts in
               data.oMi / data.oMf, except that ours also hands back a new array)
    fk out=    dynamics.frames(prm, xi, out=T)       pinocchio.framesForwardKinematics (both fill
                                                     preallocated memory)
    fk joints  dynamics.frames                       pinocchio.forwardKinematics (joints only,
                                                     no hook frame: Pinocchio does less)
    fk+read    dynamics.frames                       framesForwardKinematics, then the four
                                                     placements read as 4x4 arrays (what a user
                                                     of Pinocchio pays to hold the same result)

Binding overhead: ours is the single call minus the C time of one single call (the
scalar reference loop ``ah_dyn_rows`` over N = 1000 states, one crossing); Pinocchio's
is the same call on an empty model (no joint: the algorithm does nothing, what is left
is boost.python + eigenpy). The estimator has no Pinocchio counterpart; its step's
overhead is measured on a sample that the C core refuses at once (dt <= 0) and
compared with Pinocchio's empty-model aba, the same crossing with three arrays.

Batch: N single calls over the rows of (N, k) arrays against one batch call, N = 1000
and 10000 (the batch runs the single call's kernel vectorised across states); on one
core also against the batch filling a preallocated array (``out=``, the column of that
name); twice:
on one core (``threads=1``, this thread's CPU time like the rest) and with the default
threads (every usable core, os.sched_getaffinity; wall time on both sides of that
ratio, since the workers' time is not this thread's). Per state, single = C single +
call overhead and batch = C batch, so the one-core ratio is (C single + overhead) /
C batch: the figures show both C times. On a loaded machine the threaded ratio falls
towards the one-core one (the other cores are busy); the load average is printed.
"""
from __future__ import annotations

import os
import statistics
import time
from typing import Any, Callable

import numpy as np

__all__ = ["run", "format_result", "main"]

_CLOCKS = {"cpu": time.thread_time_ns, "wall": time.perf_counter_ns}


def _run_ns(fn: Callable[[], Any], k: int, clock: Callable[[], int]) -> float:
    t0 = clock()
    for _ in range(k):
        fn()
    return (clock() - t0) / k


def _paired(a: Callable[[], Any], b: Callable[[], Any] | None, k: int, reps: int,
            clock: Callable[[], int]) -> tuple[float, float | None, float | None]:
    """(median ns of a, median ns of b, median of the per-repeat ratios a / b)."""
    _run_ns(a, max(1, k // 4), clock)
    if b is not None:
        _run_ns(b, max(1, k // 4), clock)
    ta, tb, ratio = [], [], []
    for r in range(reps):
        if b is None:
            ta.append(_run_ns(a, k, clock))
            continue
        if r % 2:
            y, x = _run_ns(b, k, clock), _run_ns(a, k, clock)
        else:
            x, y = _run_ns(a, k, clock), _run_ns(b, k, clock)
        ta.append(x)
        tb.append(y)
        ratio.append(x / y)
    return (statistics.median(ta), statistics.median(tb) if tb else None,
            statistics.median(ratio) if ratio else None)


def _interleaved(runs: list[tuple[Callable[[], Any], int, int]], reps: int,
                 clock: Callable[[], int]) -> list[list[float]]:
    """runs: (fn, calls per repeat, units per call). Per repeat and run, ns per unit; every
    repeat times each run once, starting from a rotating run, so all see the same load."""
    for fn, k, _ in runs:
        _run_ns(fn, max(1, k // 4), clock)
    out: list[list[float]] = [[] for _ in runs]
    for r in range(reps):
        for j in range(len(runs)):
            i = (j + r) % len(runs)
            fn, k, units = runs[i]
            out[i].append(_run_ns(fn, k, clock) / units)
    return out


def _med(x: list[float]) -> float:
    return statistics.median(x)


def _pin_models(d: dict) -> tuple[Any, Any, Any, Any, Any, int]:
    """pinocchio, the UAM model + data with the hook frame, an empty model + data, the hook id."""
    from .dynamics import _pinocchio_model, _rz

    pin, model, _ = _pinocchio_model(d)
    row = d["dh"][2]   # the hook in {L2}: Rot_x(alpha) Trans_x(a) Rot_z(offset) Trans_z(d)
    ca, sa = np.cos(row["alpha"]), np.sin(row["alpha"])
    r = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]]) @ _rz(row["theta_offset"])
    p = np.array([row["a"], 0.0, 0.0]) + r @ np.array([0.0, 0.0, row["d"]])
    hook = model.addFrame(pin.Frame("hook", model.njoints - 1, 0, pin.SE3(r, p), pin.FrameType.OP_FRAME))
    empty = pin.Model()
    return pin, model, model.createData(), empty, empty.createData(), hook


def _states(xi: np.ndarray, nu: np.ndarray, ub: np.ndarray, n: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(0)
    X = np.tile(xi, (n, 1))
    X[:, 7:9] = rng.uniform(-1.5, 1.5, (n, 2))
    V = np.tile(nu, (n, 1)) + rng.normal(0.0, 0.1, (n, 8))
    U = np.tile(ub, (n, 1)) + rng.normal(0.0, 0.1, (n, 8))
    return X, V, U


_ROWS = {"aba": 0, "rnea": 1, "crba": 2, "fk": 3}   # AH_DYN_ROWS_* of ah_dyn_batch.h


def _c_rows(D: Any, prm: Any, X: np.ndarray, V: np.ndarray, U: np.ndarray,
            A: np.ndarray) -> dict[str, Callable[[], Any]]:
    """The C time of N single calls without the binding: ah_dyn_rows over the rows, one
    crossing (cffi, arguments converted once, outside the timed call)."""
    from ..core.ffi import ffi, lib

    model, n = D._model(prm), X.shape[0]
    out = np.empty((n, 64))
    keep = [ffi.from_buffer("double[]", a) for a in (X, V, U, A, out)]
    px, pv, pu, pa, po = keep
    bad = ffi.new("long *")
    third = {"aba": pu, "rnea": pa, "crba": pu, "fk": pu}
    return {name: (lambda w=w, c=third[name]: (keep, lib.ah_dyn_rows(w, model, n, px, pv, c, po, bad)))
            for name, w in _ROWS.items()}


def run(reps: int = 41, calls: int = 200, batch_sizes: tuple[int, ...] = (1000, 10000),
        clock: str = "cpu") -> dict[str, Any]:
    from .. import dynamics as D
    from .. import params as _params
    from .. import rotation
    from ..estimator import Estimator
    from .dynamics import NU, U_B, XI

    tick = _CLOCKS[clock]
    load0 = os.getloadavg()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    prm = _params.default()
    xi, nu, ub = XI.copy(), NU.copy(), U_B.copy()
    xi[3:7] /= np.linalg.norm(xi[3:7])
    nu_dot = D.aba(prm, xi, nu, ub)
    T = np.empty((4, 4, 4))
    try:
        pin, model, data, m0, d0, hook = _pin_models(prm.to_dict())
        version = pin.__version__
    except ImportError:
        pin = None
        version = None
    ours: dict[str, Callable[[], Any]] = {
        "aba": lambda: D.aba(prm, xi, nu, ub),
        "rnea": lambda: D.rnea(prm, xi, nu, nu_dot),
        "crba": lambda: D.mass_matrix(prm, xi),
        "fk": lambda: D.frames(prm, xi),
        "fk out=": lambda: D.frames(prm, xi, out=T),
        "fk joints": lambda: D.frames(prm, xi),
        "fk+read": lambda: D.frames(prm, xi),
    }
    theirs: dict[str, Callable[[], Any]] = {}
    empty: dict[str, Callable[[], Any]] = {}
    same_model = None
    if pin is not None:
        q = np.concatenate([xi[:3], xi[4:7], xi[3:4], xi[7:9]])
        v = np.concatenate([rotation.to_matrix(xi[3:7]).T @ nu[:3], nu[3:8]])
        theirs = {
            "aba": lambda: pin.aba(model, data, q, v, ub),
            "rnea": lambda: pin.rnea(model, data, q, v, nu_dot),
            "crba": lambda: pin.crba(model, data, q),
            "fk": lambda: pin.framesForwardKinematics(model, data, q),
            "fk out=": lambda: pin.framesForwardKinematics(model, data, q),
            "fk joints": lambda: pin.forwardKinematics(model, data, q),
            "fk+read": lambda: (pin.framesForwardKinematics(model, data, q), data.oMi[1].homogeneous,
                                data.oMi[2].homogeneous, data.oMi[3].homogeneous, data.oMf[hook].homogeneous),
        }
        z = np.zeros(0)
        empty = {
            "aba": lambda: pin.aba(m0, d0, z, z, z),
            "rnea": lambda: pin.rnea(m0, d0, z, z, z),
            "crba": lambda: pin.crba(m0, d0, z),
            "fk": lambda: pin.framesForwardKinematics(m0, d0, z),
        }
        pin.framesForwardKinematics(model, data, q)
        ref = np.array([data.oMi[k].homogeneous for k in (1, 2, 3)] + [data.oMf[hook].homogeneous])
        same_model = float(np.max(np.abs(D.frames(prm, xi) - ref)))

    # C time per state: one call over N = 1000 states, one crossing: the batch, and the
    # scalar loop of single calls (ah_dyn_rows) that the per-call overhead is taken against
    n_c = 1000
    X, V, U = _states(xi, nu, ub, n_c)
    A = D.aba_batch(prm, X, V, U)
    c_batch = {"aba": lambda: D.aba_batch(prm, X, V, U, threads=1),
               "rnea": lambda: D.rnea_batch(prm, X, V, A, threads=1),
               "crba": lambda: D.mass_matrix_batch(prm, X, threads=1),
               "fk": lambda: D.frames_batch(prm, X, threads=1)}
    c_single = _c_rows(D, prm, X, V, U, A)

    rows = []
    for name, fn in ours.items():
        base = "fk" if name == "fk out=" else name   # the same C work and Pinocchio call as fk
        runs = [(fn, calls, 1)]
        idx: dict[str, int] = {}
        for key, extra in (("pin", theirs.get(name) and (theirs[name], calls, 1)),
                           ("c", base in c_single and (c_single[base], 1, n_c)),
                           ("cb", base in c_batch and (c_batch[base], 1, n_c)),
                           ("empty", base in empty and (empty[base], calls, 1))):
            if extra:
                idx[key] = len(runs)
                runs.append(extra)
        t = _interleaved(runs, reps, tick)
        row: dict[str, Any] = {"function": name, "aerohook_ns": _med(t[0]), "pinocchio_ns": None, "ratio": None}
        if "pin" in idx:
            tp = t[idx["pin"]]
            row.update(pinocchio_ns=_med(tp), ratio=_med([x / y for x, y in zip(t[0], tp)]))
        if "cb" in idx:
            row.update(c_batch_ns=_med(t[idx["cb"]]))
        if "c" in idx:
            tc = t[idx["c"]]
            ovh = [x - c for x, c in zip(t[0], tc)]
            row.update(c_ns=_med(tc), overhead_ns=_med(ovh))
            if "empty" in idx:
                te = t[idx["empty"]]
                row.update(pinocchio_overhead_ns=_med(te), overhead_ratio=_med([o / e for o, e in zip(ovh, te)]))
        rows.append(row)

    # the estimator step
    est = Estimator(prm)
    rng = np.random.default_rng(1)
    G = rng.normal(0.0, 0.02, (n_c, 3))
    Acc = rng.normal(0.0, 0.1, (n_c, 3)) + [0.0, 0.0, 9.8]
    g_rows, a_rows = list(G), list(Acc)
    it = iter(range(1 << 62))

    def predict() -> None:
        k = next(it) % n_c
        est.predict(g_rows[k], a_rows[k], 0.002)

    runs = [(predict, calls, 1), (lambda: est.predict_rows(G, Acc, 0.002), 1, n_c),
            (lambda: est.predict(g_rows[0], a_rows[0], -1.0), calls, 1)]
    if "aba" in empty:
        runs.append((empty["aba"], calls, 1))
    t = _interleaved(runs, max(5, reps // 2), tick)
    row = {"function": "est predict", "aerohook_ns": _med(t[0]), "pinocchio_ns": None, "ratio": None,
           "c_ns": _med(t[1]), "overhead_ns": _med(t[2])}
    if len(t) > 3:
        row.update(pinocchio_overhead_ns=_med(t[3]), overhead_ratio=_med([o / e for o, e in zip(t[2], t[3])]))
    rows.append(row)

    # batch throughput: N single calls over the rows against one batch call
    batches = []
    for n in batch_sizes:
        X, V, U = _states(xi, nu, ub, n)
        A = D.aba_batch(prm, X, V, U)
        rx, rv, ru, ra = list(X), list(V), list(U), list(A)
        G = rng.normal(0.0, 0.02, (n, 3))
        Acc = rng.normal(0.0, 0.1, (n, 3)) + [0.0, 0.0, 9.8]
        rg, rac = list(G), list(Acc)
        est_s, est_b = Estimator(prm), Estimator(prm)
        pairs: dict[str, tuple[Callable[[], Any], Callable[[], Any]]] = {
            "aba": (lambda: [D.aba(prm, x, v, u) for x, v, u in zip(rx, rv, ru)],
                    lambda: D.aba_batch(prm, X, V, U, threads=1)),
            "rnea": (lambda: [D.rnea(prm, x, v, a) for x, v, a in zip(rx, rv, ra)],
                     lambda: D.rnea_batch(prm, X, V, A, threads=1)),
            "crba": (lambda: [D.mass_matrix(prm, x) for x in rx], lambda: D.mass_matrix_batch(prm, X, threads=1)),
            "fk": (lambda: [D.frames(prm, x) for x in rx], lambda: D.frames_batch(prm, X, threads=1)),
            "est predict": (lambda: [est_s.predict(g, a, 0.002) for g, a in zip(rg, rac)],
                            lambda: est_b.predict_rows(G, Acc, 0.002)),
        }
        o8, o64, o444 = np.empty((n, 8)), np.empty((n, 8, 8)), np.empty((n, 4, 4, 4))
        with_out: dict[str, Callable[[], Any]] = {   # the batch filling a preallocated array (the fast path)
            "aba": lambda: D.aba_batch(prm, X, V, U, out=o8, threads=1),
            "rnea": lambda: D.rnea_batch(prm, X, V, A, out=o8, threads=1),
            "crba": lambda: D.mass_matrix_batch(prm, X, out=o64, threads=1),
            "fk": lambda: D.frames_batch(prm, X, out=o444, threads=1)}
        threaded: dict[str, Callable[[], Any]] = {
            "aba": lambda: D.aba_batch(prm, X, V, U, threads=cores),
            "rnea": lambda: D.rnea_batch(prm, X, V, A, threads=cores),
            "crba": lambda: D.mass_matrix_batch(prm, X, threads=cores),
            "fk": lambda: D.frames_batch(prm, X, threads=cores)}
        c_single = _c_rows(D, prm, X, V, U, A)
        for name, (single, batch) in pairs.items():
            # the dynamics batches: at least 7 paired repeats (3 left the medians to the host's swings)
            k_reps = max(3, reps // 8) if name == "est predict" else max(7, reps // 2)
            s_ns, b_ns, ratio = _paired(single, batch, 1, k_reps, tick)
            assert b_ns is not None
            entry = {"function": name, "n": n, "single_ns_per_state": s_ns / n, "batch_ns_per_state": b_ns / n,
                     "throughput_ratio": ratio, "overhead_ns_per_call": None, "c_single_ns_per_state": None,
                     "threads": None, "threaded_batch_ns_per_state": None, "threaded_ratio": None,
                     "out_batch_ns_per_state": None, "out_ratio": None}
            if name in with_out:
                _, o_ns, o_ratio = _paired(single, with_out[name], 1, k_reps, tick)
                assert o_ns is not None
                entry.update(out_batch_ns_per_state=o_ns / n, out_ratio=o_ratio)
            if name in c_single:
                c_ns, _, _ = _paired(c_single[name], None, 1, k_reps, tick)
                entry.update(c_single_ns_per_state=c_ns / n, overhead_ns_per_call=(s_ns - c_ns) / n)
            if name in threaded:   # wall clock: single calls, the 1-thread and the threaded batch, same repeats
                ws, w1, wt = _interleaved([(single, 1, n), (batch, 1, n), (threaded[name], 1, n)],
                                          max(7, k_reps), _CLOCKS["wall"])
                entry.update(threads=cores, wall_single_ns_per_state=_med(ws), wall_batch_ns_per_state=_med(w1),
                             threaded_batch_ns_per_state=_med(wt),
                             wall_ratio=_med([x / y for x, y in zip(ws, w1)]),
                             threaded_ratio=_med([x / y for x, y in zip(ws, wt)]),
                             thread_speedup=_med([x / y for x, y in zip(w1, wt)]))
            batches.append(entry)
    return {"rows": rows, "batch": batches, "pinocchio": version, "reps": reps, "calls": calls, "clock": clock,
            "cores": cores, "same_model_max_abs": same_model, "load_avg": [load0, os.getloadavg()]}


def _f(x: float | None, fmt: str = ".0f") -> str:
    return "-" if x is None else format(x, fmt)


def format_result(r: dict[str, Any]) -> str:
    la0, la1 = r["load_avg"]
    lines = [f"Python bindings: median ns per call, {r['reps']} repeats of {r['calls']} calls, {r['clock']} clock, "
             f"pinocchio {r['pinocchio'] or '(not installed)'}; load average {la0[0]:.2f} {la0[1]:.2f} {la0[2]:.2f} "
             f"at the start, {la1[0]:.2f} {la1[1]:.2f} {la1[2]:.2f} at the end"]
    if r["same_model_max_abs"] is not None:
        lines.append(f"same model: frames vs pinocchio oMi/oMf max |diff| = {r['same_model_max_abs']:.1e}")
    lines += [f"{'function':12s} {'aerohook':>9s} {'pinocchio':>10s} {'ratio':>6s} {'C single':>9s} {'C batch':>8s} "
              f"{'overhead':>9s} {'pin ovh':>8s} {'ovh ratio':>9s}", "-" * 87]
    for row in r["rows"]:
        lines.append(f"{row['function']:12s} {row['aerohook_ns']:9.0f} {_f(row['pinocchio_ns']):>10s} "
                     f"{_f(row['ratio'], '.2f'):>6s} {_f(row.get('c_ns')):>9s} {_f(row.get('c_batch_ns')):>8s} "
                     f"{_f(row.get('overhead_ns')):>9s} {_f(row.get('pinocchio_overhead_ns')):>8s} "
                     f"{_f(row.get('overhead_ratio'), '.2f'):>9s}")
    lines.append("ratio = aerohook / pinocchio per call, goal <= 1.0 (median of per-repeat ratios); C single = one "
                 "single call's C time (a C loop of single calls); C batch = the batch's C time per state; overhead "
                 "= call - C single (est predict: a refused sample); pin ovh = the same pinocchio call on an empty "
                 "model (est: empty-model aba)")
    k = r["cores"]
    head = f"{k} core{'s' if k != 1 else ''}"
    lines += ["", f"{'':12s} {'':6s} {'cpu clock, one core':^53s}  {'wall clock, same repeats':^30s}",
              f"{'batch':12s} {'N':>6s} {'single ns':>10s} {'1-core ns':>9s} {'1 core':>6s} {'out= ns':>8s} "
              f"{'out=':>5s} {'C single':>9s} {'call ovh':>9s} {'C x':>5s}  {'1 core':>6s} {head + ' ns':>10s} "
              f"{head:>8s} {'speedup':>7s}", "-" * 116]
    for b in r["batch"]:
        cx = (b["c_single_ns_per_state"] / b["batch_ns_per_state"]
              if b["c_single_ns_per_state"] is not None and b["batch_ns_per_state"] > 0 else None)
        label = "est rows" if b["function"] == "est predict" else b["function"] + "_batch"
        lines.append(f"{label:12s} {b['n']:6d} {b['single_ns_per_state']:10.0f} "
                     f"{b['batch_ns_per_state']:9.0f} {b['throughput_ratio']:6.1f} "
                     f"{_f(b.get('out_batch_ns_per_state')):>8s} {_f(b.get('out_ratio'), '.1f'):>5s} "
                     f"{_f(b['c_single_ns_per_state']):>9s} {_f(b['overhead_ns_per_call']):>9s} {_f(cx, '.1f'):>5s}  "
                     f"{_f(b.get('wall_ratio'), '.1f'):>6s} {_f(b.get('threaded_batch_ns_per_state')):>10s} "
                     f"{_f(b.get('threaded_ratio'), '.1f'):>8s} {_f(b.get('thread_speedup'), '.2f'):>7s}")
    lines.append(f"1 core = N single calls / one batch call with threads=1, goal >= 10 (median of per-repeat ratios, "
                 f"{r['clock']} clock); out= = the same with the result written into a preallocated array (out=, "
                 f"threads=1), in its own paired repeats; per state: single = C single + call ovh, 1-core = the "
                 f"vectorised kernel, so the ratio = (C single + call ovh) / batch; C x = C single / batch, what the "
                 f"kernel's vectorisation alone gives; wall clock: the same single calls against the batch with threads=1 (1 core) and with the "
                 f"default threads={k} (every usable core: {head}), speedup = 1-thread batch / threaded batch, all in "
                 f"the same repeats (a loaded machine leaves the extra threads little core to run on); est rows = Estimator.predict_rows against N predict calls "
                 f"(one thread: its steps are sequential)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m aerohook.bench.bindings", description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=41, help="repeats; medians are reported")
    ap.add_argument("--calls", type=int, default=200, help="calls per repeat (per-call rows)")
    ap.add_argument("--batch", type=int, nargs="+", default=[1000, 10000], help="batch sizes N")
    ap.add_argument("--clock", choices=sorted(_CLOCKS), default="cpu",
                    help="cpu: this thread's CPU time (default); wall: perf_counter")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    if a.reps < 1 or a.calls < 1 or min(a.batch) < 1:
        ap.error("--reps, --calls and --batch must be >= 1")
    r = run(a.reps, a.calls, tuple(a.batch), a.clock)
    if a.json:
        import json
        print(json.dumps(r, indent=2))
    else:
        print(format_result(r))
    return 0


if __name__ == "__main__":
    import sys
    sys.exit(main())
