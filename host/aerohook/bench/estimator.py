"""``python -m aerohook.bench.estimator``: cost of one estimator step (run manually).

Median ns per call of
  - the C loop ``ah_sim_run`` with only the IMU scheduled (IMU model + one predict
    per step, no Python in the timed region) and with encoders every step (+ one
    encoder update);
  - the same predict / encoder update through Python (``Estimator.predict``,
    ``Estimator.update_encoders``);
  - filterpy's ``UnscentedKalmanFilter`` on a problem of the same dimension (19
    states, 39 Merwe sigma points, the same constant-velocity-like linear model for
    the 13 non-attitude states, a 4-D linear measurement): predict and update.
The C figures on the Cortex-M7 (instructions) come from ``make bench``
(tests/shared_c/c/bench/bench_estimator.c).
"""
from __future__ import annotations

import statistics
import sys
import time
from typing import Callable

import numpy as np

from ..estimator import Estimator
from ..sim.sensors import SimulatedSensors, schedule

__all__ = ["run", "main"]


def _median_ns(fn: Callable[[], None], calls: int, reps: int = 7) -> float:
    fn()
    per = []
    for _ in range(reps):
        t0 = time.perf_counter_ns()
        for _ in range(calls):
            fn()
        per.append((time.perf_counter_ns() - t0) / calls)
    return statistics.median(per)


def _hover_rows(n: int) -> np.ndarray:
    rows = np.zeros((n, 20))
    rows[:, 2] = 1.0
    rows[:, 3] = 1.0
    rows[:, 19] = 9.80665
    return rows


def _c_loop(sched_rates: dict[str, float], n: int = 2001, reps: int = 7) -> float:
    rows = _hover_rows(n)
    sched = schedule(n, 1e-3, sched_rates)
    per = []
    for r in range(reps):
        est = Estimator()
        sim = SimulatedSensors(1e-3, seed=r)
        t0 = time.perf_counter_ns()
        sim.run(est, rows, sched, rec_every=n)
        per.append((time.perf_counter_ns() - t0) / (n - 1))
    return statistics.median(per)


def _filterpy(calls: int) -> tuple[float, float]:
    from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

    dt = 1e-3
    F = np.eye(19)
    F[3:6, 6:9] = dt * np.eye(3)
    F[9:11, 11:13] = dt * np.eye(2)

    def fx(x: np.ndarray, dt_: float) -> np.ndarray:
        y = F @ x
        y[6:9] += dt_ * np.sin(x[0:3])  # a small nonlinearity in the velocity rows
        return y

    def hx(x: np.ndarray) -> np.ndarray:
        return x[9:13]

    ukf = UnscentedKalmanFilter(19, 4, dt, hx, fx, MerweScaledSigmaPoints(19, alpha=1.0, beta=2.0, kappa=0.0))
    ukf.P *= 0.01
    ukf.Q = np.eye(19) * 1e-8
    ukf.R = np.eye(4) * 1e-6
    z = np.zeros(4)
    return _median_ns(ukf.predict, calls), _median_ns(lambda: ukf.update(z), calls)


def run(calls: int = 300) -> dict[str, float]:
    out: dict[str, float] = {}
    t_imu = _c_loop({})
    t_enc = _c_loop({"enc": 1000})
    out["C ah_sim_run, per step: IMU model + predict"] = t_imu
    out["C ah_sim_run, per step: + encoder model + update"] = t_enc
    est = Estimator()
    g, a = np.array([0.01, -0.02, 0.03]), np.array([0.0, 0.0, 9.81])
    k = [0]

    def predict() -> None:
        k[0] += 1
        a[0] = 1e-6 * k[0]
        est.predict(g, a, 1e-3)

    out["Python Estimator.predict"] = _median_ns(predict, calls)
    out["Python Estimator.update_encoders"] = _median_ns(lambda: est.update_encoders([0.0, 0.0], [0.0, 0.0]), calls)
    try:
        fp, fu = _filterpy(max(20, calls // 10))
        out["filterpy UKF predict (n=19)"] = fp
        out["filterpy UKF update (n=19, m=4)"] = fu
    except ImportError:  # pragma: no cover - filterpy is a test-only dependency
        out["filterpy UKF (not installed)"] = float("nan")
    return out


def main(argv: list[str] | None = None) -> int:
    res = run()
    width = max(len(k) for k in res)
    for k, v in res.items():
        print(f"{k:<{width}}  {v / 1000.0:9.2f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
