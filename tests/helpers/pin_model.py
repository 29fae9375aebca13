"""Pinocchio reference model of the UAM (test-only helper, not a test).

``build(params_dict)`` makes a free-flyer root whose joint frame is {B} (origin at
the base CoM) and two revolute-z joints placed by the modified-DH rows of the
parameter dict (SPEC section 3), with the body inertias of ``bodies``; the hook is
an operational frame "hook" on joint 2. Everything here is derived from the dict
with numpy/scipy, never from aerohook's C core, so agreement is evidence.

Pinocchio's free-flyer configuration is [p, qx, qy, qz, qw] and its velocity is the
spatial velocity in the LOCAL frame [R^T v_W, omega_B]; its accelerations are the
time derivatives of those local coordinates (spatial acceleration), so the base
acceleration converts as a_W = R (a_local + omega x v_local). The free-flyer effort
is the local wrench [f; tau] at the joint-frame origin, i.e. our u_B[0:6].
"""
from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

__all__ = ["build", "dh_placement", "rot", "to_pin", "nu_dot_from_pin", "nu_dot_to_pin",
           "u_B_to_pin_tau", "pin_tau_to_u_B", "mass_matrix_nu", "aba", "rnea"]


def _as_dict(params: Any) -> dict:
    return params.to_dict() if hasattr(params, "to_dict") else params


def dh_placement(row: dict, theta: float = 0.0) -> np.ndarray:
    """Modified (Craig) DH: Rot_x(alpha) Trans_x(a) Rot_z(theta + offset) Trans_z(d), 4x4."""
    def hom(r=None, t=(0.0, 0.0, 0.0)):
        m = np.eye(4)
        if r is not None:
            m[:3, :3] = r.as_matrix()
        m[:3, 3] = t
        return m
    return (hom(Rotation.from_euler("x", row["alpha"])) @ hom(t=(row["a"], 0.0, 0.0))
            @ hom(Rotation.from_euler("z", theta + row.get("theta_offset", 0.0))) @ hom(t=(0.0, 0.0, row["d"])))


def build(params: Any) -> tuple[pin.Model, pin.Data]:
    """Pinocchio model + data of the UAM from a parameter dict (or Params)."""
    d = _as_dict(params)
    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -float(d["gravity"])])

    def inertia(b: dict) -> pin.Inertia:
        return pin.Inertia(float(b["mass"]), np.asarray(b["com"], float), np.asarray(b["inertia"], float))

    base = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    model.appendBodyToJoint(base, inertia(d["bodies"][0]), pin.SE3.Identity())
    parent = base
    for k in range(2):
        t = dh_placement(d["dh"][k])
        jid = model.addJoint(parent, pin.JointModelRZ(), pin.SE3(t[:3, :3], t[:3, 3]), f"joint{k + 1}")
        model.appendBodyToJoint(jid, inertia(d["bodies"][k + 1]), pin.SE3.Identity())
        parent = jid
    t = dh_placement(d["dh"][2])
    model.addFrame(pin.Frame("hook", parent, 0, pin.SE3(t[:3, :3], t[:3, 3]), pin.FrameType.OP_FRAME))
    return model, model.createData()


def rot(xi) -> np.ndarray:
    """R(q) of xi (q = [w, x, y, z], body -> world) by scipy."""
    q = np.asarray(xi, float)[3:7]
    return Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()


def to_pin(xi, nu) -> tuple[np.ndarray, np.ndarray]:
    """Our (xi, nu) -> Pinocchio's (q, v)."""
    xi, nu = np.asarray(xi, float), np.asarray(nu, float)
    q = xi[3:7] / np.linalg.norm(xi[3:7])
    qp = np.concatenate([xi[:3], q[1:], q[:1], xi[7:9]])
    r = rot(xi)
    v = np.concatenate([r.T @ nu[:3], nu[3:6], nu[6:8]])
    return qp, v


def nu_dot_from_pin(xi, nu, a_pin) -> np.ndarray:
    """Pinocchio's acceleration (local spatial) -> our nu_dot (a_W of the base CoM)."""
    r = rot(xi)
    nu, a_pin = np.asarray(nu, float), np.asarray(a_pin, float)
    v_loc = r.T @ nu[:3]
    a_w = r @ (a_pin[:3] + np.cross(nu[3:6], v_loc))
    return np.concatenate([a_w, a_pin[3:8]])


def nu_dot_to_pin(xi, nu, nu_dot) -> np.ndarray:
    """Our nu_dot -> Pinocchio's acceleration (inverse of nu_dot_from_pin)."""
    r = rot(xi)
    nu, nu_dot = np.asarray(nu, float), np.asarray(nu_dot, float)
    v_loc = r.T @ nu[:3]
    return np.concatenate([r.T @ nu_dot[:3] - np.cross(nu[3:6], v_loc), nu_dot[3:8]])


def u_B_to_pin_tau(u_B) -> np.ndarray:
    """Our u_B -> Pinocchio's tau: the free-flyer effort is the local wrench at the
    base-frame origin, [f_t; tau_t], then the joint torques: the same numbers."""
    return np.asarray(u_B, float).copy()


def pin_tau_to_u_B(tau) -> np.ndarray:
    return np.asarray(tau, float).copy()


def mass_matrix_nu(model: pin.Model, data: pin.Data, xi) -> np.ndarray:
    """Pinocchio's CRBA mapped to nu coordinates: T^T M T with T = blockdiag(R^T, 1_5)."""
    qp, _ = to_pin(xi, np.zeros(8))
    m = pin.crba(model, data, qp).copy()
    m = np.triu(m) + np.triu(m, 1).T  # crba fills the upper triangle
    t = np.eye(8)
    t[:3, :3] = rot(xi).T
    return t.T @ m @ t


def aba(model: pin.Model, data: pin.Data, xi, nu, u_B) -> np.ndarray:
    """nu_dot by pinocchio.aba."""
    qp, v = to_pin(xi, nu)
    return nu_dot_from_pin(xi, nu, pin.aba(model, data, qp, v, u_B_to_pin_tau(u_B)))


def rnea(model: pin.Model, data: pin.Data, xi, nu, nu_dot) -> np.ndarray:
    """u_B by pinocchio.rnea."""
    qp, v = to_pin(xi, nu)
    return pin_tau_to_u_B(pin.rnea(model, data, qp, v, nu_dot_to_pin(xi, nu, nu_dot)))
