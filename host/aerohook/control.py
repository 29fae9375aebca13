"""Cascaded flight controller of the C core (shared_c/src/flight/ah_control.c)."""
from __future__ import annotations

import numpy as np

from .core.ffi import check, dptr, f64, ffi, lib
from .params import Params, default

__all__ = ["Controller"]


class Controller:
    """Position and attitude loops with their integrator state.

    ``gains`` is the C struct (cffi); change fields in place to tune."""

    def __init__(self, params: Params | None = None):
        self.params = params or default()
        self._vehicle = self.params.to_c()
        self.gains = ffi.new("ah_ctrl_gains_t *")
        check(lib.ah_ctrl_default_gains(self._vehicle, self.gains), "ah_ctrl_default_gains")
        self._state = ffi.new("ah_ctrl_state_t *")
        lib.ah_ctrl_reset(self._state)

    def reset(self) -> None:
        lib.ah_ctrl_reset(self._state)

    @property
    def integrators(self) -> dict[str, np.ndarray]:
        return {"rate": np.array(list(self._state.rate_int)), "velocity": np.array(list(self._state.vel_int))}

    def position(self, p_sp, p_W, v_W, q, dt: float, *, v_sp=(0.0, 0.0, 0.0), a_ff=(0.0, 0.0, 0.0),
                 yaw: float = 0.0, saturated: bool = False) -> tuple[float, np.ndarray]:
        """(collective thrust [N], attitude setpoint q_des)."""
        sp = ffi.new("ah_ctrl_pos_setpoint_t *")
        for i in range(3):
            sp.p[i], sp.v[i], sp.a[i] = float(p_sp[i]), float(v_sp[i]), float(a_ff[i])
        sp.yaw = float(yaw)
        p, v, qq = f64(p_W, (3,), "p_W"), f64(v_W, (3,), "v_W"), f64(q, (4,), "q")
        thrust = ffi.new("double *")
        q_des = np.empty(4)
        check(lib.ah_ctrl_position(self.gains, self._state, sp, dptr(p), dptr(v), dptr(qq), float(dt),
                                   int(saturated), thrust, dptr(q_des)), "ah_ctrl_position")
        return float(thrust[0]), q_des

    def attitude(self, q, q_des, omega_B, dt: float, *, omega_ff=None, saturated: bool = False) -> np.ndarray:
        """Body torque [N m] towards q_des."""
        qq, qd, w = f64(q, (4,), "q"), f64(q_des, (4,), "q_des"), f64(omega_B, (3,), "omega_B")
        tau = np.empty(3)
        ff = ffi.NULL
        if omega_ff is not None:
            ffa = f64(omega_ff, (3,), "omega_ff")
            ff = dptr(ffa)
        check(lib.ah_ctrl_attitude(self.gains, self._state, dptr(qq), dptr(qd), dptr(w), ff, float(dt),
                                   int(saturated), dptr(tau)), "ah_ctrl_attitude")
        return tau
