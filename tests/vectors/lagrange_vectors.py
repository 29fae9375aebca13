"""Reference vectors for the Euler-Lagrange model (tests/shared_c/c/test_lagrange.c, host
and Cortex-M7), computed by Pinocchio through tests/helpers/pin_model.py.

Two vehicles: the default one (read straight from params.toml, so this module does
not need the compiled aerohook core) and a perturbed one (off-centre base CoM, full
inertia tensors, non-zero DH a and theta offsets). Rows veh_* hold the parameters the
C test copies into an ah_vehicle_t; state k belongs to vehicle k // N_STATES. Per
state: xi, xi_dot (q_dot = 1/2 q (x) [0, omega], tangent to |q| = 1), u_B, and
Pinocchio's answer mapped to xi: xi_ddot (from pin.aba), e_kin and e_pot.
"""
from __future__ import annotations

import copy
import pathlib
import sys

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib  # type: ignore[no-redef]

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
from helpers import pin_model  # noqa: E402
import pinocchio as pin  # noqa: E402

N_STATES = 8  # per vehicle
SEED = 20261215
TOML = pathlib.Path(__file__).resolve().parents[2] / "host" / "aerohook" / "data" / "params.toml"


def _qmul(a, b) -> np.ndarray:
    w1, v1, w2, v2 = a[0], np.asarray(a[1:]), b[0], np.asarray(b[1:])
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def _default() -> dict:
    raw = tomllib.loads(TOML.read_text())
    return {"gravity": float(raw["gravity"]), "bodies": raw["bodies"], "dh": raw["arm"]["dh"]}


def _perturbed(d: dict, rng: np.random.Generator) -> dict:
    d = copy.deepcopy(d)
    for b in d["bodies"]:
        b["com"] = list(np.asarray(b["com"], float) + rng.normal(scale=0.03, size=3))
        rot = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        inertia = rot @ np.asarray(b["inertia"], float) @ rot.T
        b["inertia"] = (0.5 * (inertia + inertia.T)).tolist()
    for row in d["dh"]:
        row["a"] = float(rng.normal(scale=0.05))
        row["theta_offset"] = float(rng.uniform(-np.pi, np.pi))
    return d


def make() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(SEED)
    vehicles = [_default()]
    vehicles.append(_perturbed(vehicles[0], rng))
    keys = ("veh_gravity", "veh_mass", "veh_com", "veh_inertia", "veh_dh",
            "xi", "xi_dot", "u", "xi_ddot", "e_kin", "e_pot")
    out: dict[str, list] = {k: [] for k in keys}
    for d in vehicles:
        out["veh_gravity"].append([d["gravity"]])
        out["veh_mass"].append([b["mass"] for b in d["bodies"]])
        out["veh_com"].append(np.ravel([b["com"] for b in d["bodies"]]))
        out["veh_inertia"].append(np.ravel([b["inertia"] for b in d["bodies"]]))
        out["veh_dh"].append(np.ravel([[r["alpha"], r["a"], r["d"], r["theta_offset"]] for r in d["dh"]]))
        model, data = pin_model.build(d)
        for _ in range(N_STATES):
            q = rng.normal(size=4)
            q /= np.linalg.norm(q)
            xi = np.concatenate([rng.normal(size=3), q, rng.uniform(-np.pi, np.pi, 2)])
            nu = np.concatenate([rng.normal(scale=5.0, size=3), rng.normal(scale=8.0, size=3),
                                 rng.normal(scale=15.0, size=2)])
            u = rng.normal(size=8) * np.array([5.0, 5.0, 20.0, 0.5, 0.5, 0.5, 0.3, 0.3])
            nu_dot = pin_model.aba(model, data, xi, nu, u)
            q_dot = 0.5 * _qmul(q, np.r_[0.0, nu[3:6]])
            q_ddot = 0.5 * (_qmul(q_dot, np.r_[0.0, nu[3:6]]) + _qmul(q, np.r_[0.0, nu_dot[3:6]]))
            qp, vp = pin_model.to_pin(xi, nu)
            out["xi"].append(xi)
            out["xi_dot"].append(np.concatenate([nu[:3], q_dot, nu[6:8]]))
            out["u"].append(u)
            out["xi_ddot"].append(np.concatenate([nu_dot[:3], q_ddot, nu_dot[6:8]]))
            out["e_kin"].append([pin.computeKineticEnergy(model, data, qp, vp)])
            out["e_pot"].append([pin.computePotentialEnergy(model, data, qp)])
    return {k: np.asarray(v, dtype=np.float64) for k, v in out.items()}
