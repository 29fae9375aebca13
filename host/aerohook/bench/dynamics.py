"""``python -m aerohook.bench.dynamics`` / ``aerohook bench dynamics``: cost of the dynamics.

Median ns per call over repeated batches of:
  - C loops (no Python in the timed region; ah_timing.h): ABA and RNEA from the
    vehicle struct (they build the model, a few trig calls) and on a prebuilt model
    (``_md``, what the plant uses), the Euler-Lagrange forward dynamics (if the core
    has it), and one RK4 plant step (``ah_plant_run``: rotors, drag, friction, limits
    and four ABA calls);
  - through Python: ``aerohook.dynamics.aba`` next to ``pinocchio.aba`` (test-only
    dependency, imported lazily; reported as missing when absent) on the same state.
"""
from __future__ import annotations

import statistics
import sys
import time
from typing import Any, Callable

import numpy as np

from .. import params as _params
from .. import rotation
from ..core.ffi import check, dptr, ffi, lib

__all__ = ["run", "main"]

XI = np.array([0.1, -0.2, 0.5, 0.9512, 0.1, -0.2, 0.2, 0.7, -0.9])
NU = np.array([0.3, -0.1, 0.2, 0.4, -0.6, 1.1, 1.5, -2.0])
U_B = np.array([0.2, -0.1, 15.0, 0.01, -0.02, 0.005, 0.05, -0.03])


def _median_ns(batch: Callable[[int], None], n: int, reps: int) -> float:
    batch(max(1, n // 10))  # warm-up
    per = []
    for _ in range(reps):
        t0 = time.perf_counter_ns()
        batch(n)
        per.append((time.perf_counter_ns() - t0) / n)
    return statistics.median(per)


def _pinocchio_model(d: dict) -> Any:
    import pinocchio as pin

    def dh(row: dict) -> Any:
        ca, sa = np.cos(row["alpha"]), np.sin(row["alpha"])
        r = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]]) @ _rz(row["theta_offset"])
        p = np.array([row["a"], 0.0, 0.0]) + r @ np.array([0.0, 0.0, row["d"]])
        return pin.SE3(r, p)

    def inertia(b: dict) -> Any:
        return pin.Inertia(b["mass"], np.asarray(b["com"], float), np.asarray(b["inertia"], float))

    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -d["gravity"]])
    j = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    model.appendBodyToJoint(j, inertia(d["bodies"][0]), pin.SE3.Identity())
    for k in range(2):
        j = model.addJoint(j, pin.JointModelRZ(), dh(d["dh"][k]), f"joint{k + 1}")
        model.appendBodyToJoint(j, inertia(d["bodies"][k + 1]), pin.SE3.Identity())
    return pin, model, model.createData()


def _rz(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def run(reps: int = 15, n: int = 2000) -> list[tuple[str, float | None, str]]:
    """[(name, ns per call or None, note)]; the first row is the C ABA (the ratio base)."""
    prm = _params.default()
    p = prm.to_c()
    m = ffi.new("ah_dyn_model_t *")
    check(lib.ah_dyn_model_from_vehicle(p, m), "ah_dyn_model_from_vehicle")
    xi, nu, ub = XI.copy(), NU.copy(), U_B.copy()
    xi[3:7] /= np.linalg.norm(xi[3:7])
    out = np.zeros(9)
    chk = ffi.new("double *")
    rows: list[tuple[str, float | None, str]] = []

    def c_loop(name: str, kind: str, fname: str, a, b, c, note: str) -> None:
        if not hasattr(lib, fname):
            rows.append((name, None, f"{fname} not in this build"))
            return
        fp = ffi.addressof(lib, fname)
        if kind == "p":
            fn = ffi.cast("ah_dyn_fn_t", fp)
            batch = lambda k: check(lib.ah_repeat_dyn(fn, p, dptr(a), dptr(b), dptr(c), dptr(out), k, chk), fname)
        elif kind == "md":
            fn = ffi.cast("ah_dyn_md_fn_t", fp)
            batch = lambda k: check(lib.ah_repeat_dyn_md(fn, m, dptr(a), dptr(b), dptr(c), dptr(out), k, chk), fname)
        else:
            fn = ffi.cast("ah_dyn_v_fn_t", fp)
            batch = lambda k: check(lib.ah_repeat_dyn_v(fn, p, 1.0, dptr(a), dptr(b), dptr(c), dptr(out), k, chk),
                                    fname)
        rows.append((name, _median_ns(batch, n, reps), note))

    nu_dot = np.zeros(8)
    check(lib.ah_aba(p, dptr(xi), dptr(nu), dptr(ub), dptr(nu_dot)), "ah_aba")
    xi_dot = np.zeros(9)
    check(lib.ah_xi_dot_from_nu(dptr(xi), dptr(nu), dptr(xi_dot)), "ah_xi_dot_from_nu")
    c_loop("C ah_aba", "p", "ah_aba", xi, nu, ub, "C loop, builds the model each call")
    c_loop("C ah_aba_md", "md", "ah_aba_md", xi, nu, ub, "C loop, prebuilt model")
    c_loop("C ah_rnea", "p", "ah_rnea", xi, nu, nu_dot, "C loop")
    c_loop("C ah_rnea_md", "md", "ah_rnea_md", xi, nu, nu_dot, "C loop, prebuilt model")
    c_loop("C ah_lagrange_fd (Euler-Lagrange)", "v", "ah_lagrange_fd", xi, xi_dot, ub, "C loop, eqs 3.59-3.79")

    # one RK4 plant step: hover, arm hanging, every effect on; the state is reset per batch
    cfg = ffi.new("ah_plant_config_t *")
    lib.ah_plant_config_default(cfg)
    inp = ffi.new("ah_plant_input_t *")
    for i in range(4):
        inp.throttle[i] = 51.0
    inp.joint_cmd[0], inp.joint_cmd[1] = 0.01, -0.01
    s = ffi.new("ah_plant_state_t *")

    def plant_batch(k: int) -> None:
        lib.ah_plant_state_init(s, [0.0, 0.0, 0.5], [0.0, 0.0], 51.0 * prm["rotors"]["k_r"])
        check(lib.ah_plant_run(p, m, cfg, inp, 1e-3, k, s), "ah_plant_run")

    rows.append(("C ah_plant_step (RK4)", _median_ns(plant_batch, n, reps), "C loop (ah_plant_run), 4 ABA + actuators"))
    cfg.integrator = lib.AH_PLANT_SEMI_IMPLICIT
    rows.append(("C ah_plant_step (semi-implicit)", _median_ns(plant_batch, n, reps), "C loop, 1 ABA + actuators"))

    from .. import dynamics

    rows.append(("Python aerohook.dynamics.aba", _median_ns(lambda k: [dynamics.aba(prm, xi, nu, ub) for _ in range(k)],
                                                             n // 4, reps), "numpy in/out through cffi"))
    try:
        pin, model, data = _pinocchio_model(prm.to_dict())
    except ImportError:
        rows.append(("Python pinocchio.aba", None, "pinocchio not installed (test-only dependency)"))
    else:
        r = rotation.to_matrix(xi[3:7])
        q_pin = np.concatenate([xi[:3], xi[4:7], xi[3:4], xi[7:9]])
        v_pin = np.concatenate([r.T @ nu[:3], nu[3:8]])
        rows.append(("Python pinocchio.aba", _median_ns(lambda k: [pin.aba(model, data, q_pin, v_pin, ub)
                                                                   for _ in range(k)], n // 4, reps),
                     f"pinocchio {pin.__version__} Python binding"))
    return rows


def format_table(rows: list[tuple[str, float | None, str]]) -> str:
    base = rows[0][1]
    lines = [f"{'benchmark':36s} {'ns/call':>10s} {'x C ABA':>8s}  note", "-" * 96]
    for name, ns, note in rows:
        if ns is None:
            lines.append(f"{name:36s} {'-':>10s} {'-':>8s}  {note}")
        else:
            lines.append(f"{name:36s} {ns:10.0f} {ns / base:8.2f}  {note}")
    py = {name: ns for name, ns, _ in rows}
    a, b = py.get("Python aerohook.dynamics.aba"), py.get("Python pinocchio.aba")
    if a and b:
        lines.append(f"Python wrappers: aerohook.dynamics.aba / pinocchio.aba = {a / b:.2f}")
    c, l = py.get("C ah_aba"), py.get("C ah_lagrange_fd (Euler-Lagrange)")
    if c and l:
        lines.append(f"Euler-Lagrange forward dynamics / ABA (C) = {l / c:.2f}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m aerohook.bench.dynamics", description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=15)
    ap.add_argument("--calls", type=int, default=2000)
    a = ap.parse_args(argv)
    if a.reps < 1 or a.calls < 8:
        ap.error("--reps >= 1 and --calls >= 8")
    print("dynamics benchmark (median ns per call; x C ABA = ratio to the C ah_aba loop)")
    print(format_table(run(a.reps, a.calls)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
