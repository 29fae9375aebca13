"""The Python lockstep step of ``aerohook.sim.sitl.Sitl`` (a mixin of it): what the compiled
stepper (sitl_lockstep, firmware/hostlib/capi/lockstep_api.cpp) does, kept for the
configurations it does not cover (a signing ground station, a scenario hook replacing a
per-step method) and, with ``Sitl.force_python``, as the reference its
tests compare it with, step for step and byte for byte. The chips are the C++ register
models of firmware/hostlib/chips either way.
"""
from __future__ import annotations

import math

import numpy as np

from ..core import ffi as _core
from .. import params as _params
from .world import Truth

__all__ = ["PythonStep", "G0", "P0_PA", "MAG_W"]

LINK_USB, LINK_COMPANION = 0, 1
G0 = 9.80665
P0_PA = 101325.0
# Earth field in {W} ENU [T]: the estimator's reference direction (ah_est_default_params), 0.47 gauss
MAG_W = np.array([0.0, 0.2e-4, -0.43e-4])
_MAG_W = tuple(MAG_W.tolist())
_CAMERA_COV = [float("nan")] + [0.0] * 20  # "covariance unknown" (MAVLink: NaN in the first element)


def _world_to_body(q: list[float], v_W: tuple[float, float, float]) -> tuple[float, float, float]:
    """R(q)^T v_W for a quaternion [w, x, y, z] (normalised here, as scipy's from_quat does), in plain floats."""
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    r00, r01, r02 = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    r10, r11, r12 = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    r20, r21, r22 = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    a, b, c = v_W
    return r00 * a + r10 * b + r20 * c, r01 * a + r11 * b + r21 * c, r02 * a + r12 * b + r22 * c


def _quat_mul(a, b) -> tuple[float, float, float, float]:
    """Hamilton product a b of quaternions [w, x, y, z]."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def _rotvec_to_quat(v) -> tuple[float, float, float, float]:
    """Unit quaternion [w, x, y, z] of the rotation vector v [rad] (series near zero, as scipy)."""
    x, y, z = v
    th = math.sqrt(x * x + y * y + z * z)
    k = 0.5 - th * th / 48.0 + th ** 4 / 3840.0 if th <= 1e-3 else math.sin(0.5 * th) / th
    return math.cos(0.5 * th), k * x, k * y, k * z


def _camera_pose_ned(p_W, q_WB) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """_enu_to_ned_pose in plain floats: ENU position and FLU->ENU quaternion [w,x,y,z] ->
    NED position, (roll, pitch, yaw) of FRD->NED (R_ned = T_W R T_B, ZYX Euler angles)."""
    w, x, y, z = q_WB
    n2 = w * w + x * x + y * y + z * z
    r00 = 1.0 - 2.0 * (y * y + z * z) / n2
    r10 = 2.0 * (x * y + z * w) / n2
    r20, r21 = 2.0 * (x * z - y * w) / n2, 2.0 * (y * z + x * w) / n2
    r22 = 1.0 - 2.0 * (x * x + y * y) / n2
    # R_ned: rows (R[1], R[0], -R[2]) times columns (1, -1, -1)
    yaw = math.atan2(r00, r10)
    pitch = math.asin(max(-1.0, min(1.0, r20)))
    roll = math.atan2(r21, r22)
    return (p_W[1], p_W[0], -p_W[2]), (roll, pitch, yaw)


class PythonStep:
    """Sitl's step in Python (self is the Sitl)."""

    def _set_chips(self, tr: Truth) -> None:
        c = self.cfg
        frozen = self.imu_frozen & 3  # 1 LSM6DSOX, 2 MPU6050 keep their last sample
        if frozen == 3:
            return self._set_slow_chips(tr)
        sf, om = tr.specific_force_B.tolist(), tr.omega_B.tolist()
        nx, ny, nz = self._gauss3(c.accel_sigma)
        ba, bg = c.accel_bias, c.gyro_bias
        f = (sf[0] + nx + ba[0], sf[1] + ny + ba[1], sf[2] + nz + ba[2])
        nx, ny, nz = self._gauss3(c.gyro_sigma)
        w = (om[0] + nx + bg[0], om[1] + ny + bg[1], om[2] + nz + bg[2])
        if frozen:  # the live one alone (both are mounted in {B})
            (self.fast.mpu if frozen == 1 else self.fast.lsm).set_truth(specific_force=f, rate=w)
        elif self.fast.set_truth_raw(*f, *w):  # one C call for both chips
            raise ValueError(f"specific_force and rate must be finite, got {f!r}, {w!r}")
        self._set_slow_chips(tr)

    def _set_slow_chips(self, tr: Truth) -> None:
        """Magnetometers and barometers, at their output rates (every 5th step)."""
        c = self.cfg
        if self._steps % 5 == 0:  # the chips' own output rates are <= 200 Hz for field and pressure
            m_B = _world_to_body(tr.xi[3:7].tolist(), _MAG_W)
            hi = c.mag_hard_iron
            if hi != (0.0, 0.0, 0.0):
                m_B = (m_B[0] + hi[0], m_B[1] + hi[1], m_B[2] + hi[2])
            if self.fast.set_field_raw(*m_B):
                raise ValueError(f"field must be finite, got {m_B!r}")
            h = tr.xi[2]
            p = P0_PA * (1.0 - 2.25577e-5 * h) ** 5.25588
            if self._fast_baro.set_truth_raw(p, 25.0):  # one C call for both
                raise ValueError(f"pressure must be finite, got {p!r}")

    def _camera(self, tr: Truth) -> None:
        c = self.cfg
        if c.camera_hz <= 0 or self.t_us < self._next_cam_us:
            return
        self._next_cam_us += int(round(1e6 / c.camera_hz))
        xi = tr.xi.tolist()
        if self._cam is not None:  # faults on: the frame goes through the camera model
            pose = self._camera_through_model(xi)
            if pose is None:
                return
            p, q = pose
        else:
            nx, ny, nz = self._gauss3(c.camera_pos_sigma)
            p = (xi[0] + nx, xi[1] + ny, xi[2] + nz)
            # the measured attitude: the truth composed with a small rotation (body side)
            q = _quat_mul(xi[3:7], _rotvec_to_quat(self._gauss3(c.camera_att_sigma)))
        self.camera_frames["sent"] += 1
        p_ned, rpy = _camera_pose_ned(p, q)
        m = self.pi.vision_position_estimate_encode(self.t_us, *p_ned, *rpy, _CAMERA_COV, 0)
        if c.camera_latency_s > 0.0:  # stamped at the exposure, delivered late
            self._cam_late.append((self.t_us + int(round(c.camera_latency_s * 1e6)), bytes(m.pack(self.pi))))
        else:
            self.send(LINK_COMPANION, m.pack(self.pi))

    def _camera_deliver(self) -> None:
        late = self._cam_late
        while late and late[0][0] <= self.t_us:
            self.send(LINK_COMPANION, late.pop(0)[1])

    @staticmethod
    def _camera_fault_model(c: SitlConfig):
        """The shared_c marker camera model (ah_sens_camera) when a camera fault is on, else None
        (the fault-free frames keep the noise stream of before). The Pi knows the nominal extrinsics."""
        for name in ("camera_p_drop", "camera_p_flip"):
            v = getattr(c, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 <= v <= 1.0):
                raise ValueError(f"SitlConfig.{name} must be a probability in [0, 1], got {v!r}")
        if c.camera_p_drop == 0.0 and c.camera_p_flip == 0.0:
            return None
        ffi, lib = _core.ffi, _core.lib
        m = ffi.new("ah_cam_model_t *")
        vehicle = _params.default().to_c()
        lib.ah_sens_default_cam(vehicle, m)  # marker at the origin of {W}, level
        m.pos_sigma, m.att_sigma = c.camera_pos_sigma, c.camera_att_sigma
        m.p_drop, m.p_flip = float(c.camera_p_drop), float(c.camera_p_flip)
        rng = ffi.new("ah_rng_t *")
        lib.ah_rng_seed(rng, (int(c.seed) ^ 0xCA3E7A) & 0xFFFFFFFFFFFFFFFF)  # its own stream, seeded by the run
        bufs = [ffi.new("double[3]"), ffi.new("double[4]"), ffi.new("double[3]"), ffi.new("double[4]")]
        return m, rng, bufs, tuple(m.camera_pos_B), tuple(m.camera_q_BC)

    def _camera_through_model(self, xi: list[float]):
        """The body pose the Pi computes from one camera frame (None: frame lost): the model's
        camera pose {C} in {W}, taken back through the extrinsics (q_WB = q_WC q_BC^-1, p = p_WC - R_WB r_C)."""
        m, rng, (p_W, q_WB, p_WC, q_WC), r_C, q_BC = self._cam
        for i in range(3):
            p_W[i] = xi[i]
        for i in range(4):
            q_WB[i] = xi[3 + i]
        res = _core.lib.ah_sens_camera(m, rng, p_W, q_WB, p_WC, q_WC)
        if res == _core.lib.AH_CAM_DROPPED:
            self.camera_frames["dropped"] += 1
            return None
        if res == _core.lib.AH_CAM_FLIPPED:
            self.camera_frames["flipped"] += 1
        q = _quat_mul(tuple(q_WC), (q_BC[0], -q_BC[1], -q_BC[2], -q_BC[3]))
        lever = _world_to_body((q[0], -q[1], -q[2], -q[3]), r_C)  # R(q) r_C
        return (p_WC[0] - lever[0], p_WC[1] - lever[1], p_WC[2] - lever[2]), q

    def _gcs(self) -> None:
        if self.cfg.gcs_heartbeat_hz <= 0 or self.t_us < self._next_hb_us:
            return
        self._next_hb_us += int(round(1e6 / self.cfg.gcs_heartbeat_hz))
        m = self.gcs.heartbeat_encode(6, 8, 0, 0, 0)  # MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID
        self.send(LINK_USB, m.pack(self.gcs))

    def _exchange_dxl(self) -> None:
        """The servos answer the firmware's RS485 wire: set_joint, transmit at the UART's rate,
        replies pushed back at their start times, all in one C++ call."""
        if self.dxl_silent:  # what the firmware sends goes nowhere; nothing comes back
            self.lib.ah_app_dxl_take_wire(self._tx, 1 << 17)
            return
        xi, nu = self.truth.xi, self.truth.nu
        if self._exchange_raw(xi[7], xi[8], nu[6], nu[7], self.t_us * 1e-6) < 0:
            self.servos.exchange((xi[7], xi[8]), (nu[6], nu[7]), self.t_us * 1e-6)  # raises, saying why

    def _drain_links(self) -> None:
        for link in (LINK_USB, LINK_COMPANION):
            n = self.lib.ah_app_link_take_tx(link, self._tx, 1 << 17)
            if not n:
                continue
            data = bytes(self.ffi.buffer(self._tx, n))
            if self.on_tx is not None:
                self.on_tx(link, data, self.t_us)
            if link == LINK_USB and self.keep_messages:
                self.received.extend(self.gcs_rx.parse_buffer(data) or [])

    def _step_python(self) -> Truth:
        """Sitl.step in Python: what the compiled stepper does, for the configurations it does not cover."""
        c = self.cfg
        tr = self.truth
        self._set_chips(tr)
        self._camera(tr)
        if self._cam_late:
            self._camera_deliver()
        self._gcs()
        if c.state_source == "truth":
            self.lib.ah_app_set_external_state(tr.xi.tolist(), tr.nu.tolist())
        t0 = self.lib.ah_sim_time_us()
        # the pass runs at the start of the period; the servos answer what it sent
        # while the rest of the period elapses
        self.lib.ah_app_advance(min(100, c.dt_us))
        self.raise_pending()
        self._exchange_dxl()
        spent = (self.lib.ah_sim_time_us() - t0) & 0xFFFFFFFF
        if spent < c.dt_us:
            self.lib.ah_app_advance(c.dt_us - spent)
            self.raise_pending()
        self._drain_links()
        # actuators: PWM pins -> ESC input decoders; servo goal current -> joint current
        t_s = self.t_us * 1e-6
        throttle = self.throttle
        throttle[:] = self._fast_esc.step(t_s)
        current = self.joint_current
        cur = self._servo_current
        current[0], current[1] = cur(0), cur(1)
        self.truth = self.world.step(c.dt_us * 1e-6, throttle, current, battery_v=c.battery_v)
        self.t_us += c.dt_us
        self._steps += 1
        return self.truth
