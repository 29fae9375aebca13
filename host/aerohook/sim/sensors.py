"""Simulated sensors (shared_c/src/sim/ah_sensors.c) and the C "fly N steps" loop
(shared_c/src/flight/ah_est_sim.c) that feeds them through an ``Estimator``.

``schedule`` builds the per-step sensor / fault bit array, ``SimulatedSensors``
holds one set of sensor models with its own seeded RNG, and ``run`` flies a truth
trajectory (rows laid out as in ah_est_sim.h) through the estimator in C.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..core.ffi import ffi, lib
from ..estimator import Estimator

__all__ = ["SimulatedSensors", "schedule", "BITS", "EVENTS", "TRUTH_COLS"]

TRUTH_COLS = lib.AH_SIM_TRUTH_COLS
BITS = {"enc": lib.AH_SIM_ENC, "baro": lib.AH_SIM_BARO, "mag": lib.AH_SIM_MAG, "cam": lib.AH_SIM_CAM,
        "nan_gyro": lib.AH_SIM_NAN_GYRO, "stuck_accel": lib.AH_SIM_STUCK_ACCEL, "cam_offset": lib.AH_SIM_CAM_OFFSET}
EVENTS = {"cam_accepted": lib.AH_SIM_EV_CAM_ACCEPTED, "cam_gated": lib.AH_SIM_EV_CAM_GATED,
          "cam_invalid": lib.AH_SIM_EV_CAM_INVALID, "cam_dropped": lib.AH_SIM_EV_CAM_DROPPED,
          "cam_flipped": lib.AH_SIM_EV_CAM_FLIPPED, "imu_rejected": lib.AH_SIM_EV_IMU_REJECTED,
          "accel_stuck": lib.AH_SIM_EV_ACCEL_STUCK, "meas_gated": lib.AH_SIM_EV_MEAS_GATED,
          "cam_timeout": lib.AH_SIM_EV_CAM_TIMEOUT}


def schedule(n: int, dt: float, rates: dict[str, float]) -> np.ndarray:
    """uint8 bits per IMU step: sensor name -> rate [Hz] (enc, baro, mag, cam)."""
    sched = np.zeros(n, dtype=np.uint8)
    k = np.arange(n)
    for name, hz in rates.items():
        if hz <= 0:
            continue
        every = int(round(1.0 / (hz * dt)))
        if every < 1:
            raise ValueError(f"{name} rate {hz} Hz exceeds the IMU rate")
        sched[(k % every == 0) & (k > 0)] |= BITS[name]
    return sched


class SimulatedSensors:
    """One set of sensor models (C ``ah_sim_t``) with its own seeded RNG."""

    def __init__(self, dt: float, seed: int, params: Any = None, **models: Any):
        from .. import params as params_mod

        prm = params if params is not None else params_mod.default()
        self._vehicle = prm.to_c()
        self._s = ffi.new("ah_sim_t *")
        lib.ah_sim_default(self._vehicle, float(dt), self._s)
        self._rng = ffi.new("ah_rng_t *")
        lib.ah_rng_seed(self._rng, int(seed) & 0xFFFFFFFFFFFFFFFF)
        for key, value in models.items():
            self.set(key, value)

    def set(self, key: str, value: Any) -> None:
        """``set('cam.p_flip', 0.1)``, ``set('imu_state.b_g', [..])``, ``set('cam_latency_steps', 20)``."""
        obj = self._s
        parts = key.replace("__", ".").split(".")
        for part in parts[:-1]:
            obj = getattr(obj, part)
        cur = getattr(obj, parts[-1])
        if isinstance(cur, (int, float)):
            setattr(obj, parts[-1], type(cur)(value))
        else:
            arr = np.asarray(value, dtype=float).ravel()
            if arr.size != len(cur):
                raise ValueError(f"{key} needs {len(cur)} numbers")
            for i, v in enumerate(arr):
                cur[i] = float(v)

    @property
    def c(self):
        return self._s

    def true_biases(self) -> tuple[np.ndarray, np.ndarray]:
        st = self._s.imu_state
        return np.array(list(st.b_a)), np.array(list(st.b_g))

    def run(self, est: Estimator, rows: np.ndarray, sched: np.ndarray, rec_every: int = 1,
            ) -> dict[str, np.ndarray]:
        """Fly ``rows`` (n x 20 truth) through ``est``; returns err (m x 19, filter
        error coordinates), nees (m), events (n) and the step index of each record."""
        rows = np.ascontiguousarray(rows, dtype=np.float64)
        sched = np.ascontiguousarray(sched, dtype=np.uint8)
        n = rows.shape[0]
        if rows.shape != (n, TRUTH_COLS) or sched.shape != (n,):
            raise ValueError(f"rows must be (n, {TRUTH_COLS}) and sched (n,)")
        m = (n - 1) // rec_every
        err = np.zeros((max(m, 1), 19))
        nees = np.zeros(max(m, 1))
        events = np.zeros(n, dtype=np.int32)
        e, p = est.c_state
        got = lib.ah_sim_run(self._s, e, p, self._rng, ffi.cast("double *", ffi.from_buffer(rows)),
                             ffi.cast("uint8_t *", ffi.from_buffer(sched)), n, rec_every,
                             ffi.cast("double *", ffi.from_buffer(err)), ffi.cast("double *", ffi.from_buffer(nees)),
                             ffi.cast("int32_t *", ffi.from_buffer(events)))
        if got < 0:
            raise ValueError(f"ah_sim_run failed (status {got})")
        steps = rec_every * (np.arange(got) + 1)
        return {"err": err[:got], "nees": nees[:got], "events": events, "steps": steps}
