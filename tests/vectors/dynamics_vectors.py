"""Dynamics reference vectors from Pinocchio (through tests/helpers/pin_model.py) for the C
test tests/shared_c/c/test_dynamics.c, which runs on the host and on the Cortex-M7.

Two vehicles: the default one (read straight from params.toml, so this module does
not need the compiled aerohook core) and a perturbed one with an off-centre base
CoM, full inertia tensors and non-zero DH a / theta offsets. Per vehicle, the rows of
veh_* hold the parameters the C test copies into an ah_vehicle_t; per state, xi, nu,
u_B and Pinocchio's nu_dot (aba), u_rnea = rnea(nu_dot_in), the mass matrix in nu
coordinates and the CoMs and hook in {W}.
"""
from __future__ import annotations

import copy
import pathlib
import sys

import numpy as np
from scipy.spatial.transform import Rotation

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib  # type: ignore[no-redef]

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
from helpers import pin_model  # noqa: E402
import pinocchio as pin  # noqa: E402

N_STATES = 6  # per vehicle
SEED = 20261214
TOML = pathlib.Path(__file__).resolve().parents[2] / "host" / "aerohook" / "data" / "params.toml"


def default_dict() -> dict:
    raw = tomllib.loads(TOML.read_text())
    return {"gravity": float(raw["gravity"]), "bodies": raw["bodies"], "dh": raw["arm"]["dh"]}


def perturbed(d: dict, rng: np.random.Generator) -> dict:
    d = copy.deepcopy(d)
    for b in d["bodies"]:
        b["com"] = list(np.asarray(b["com"], float) + rng.normal(scale=0.03, size=3))
        size = np.sqrt(np.trace(np.asarray(b["inertia"], float)) / b["mass"])
        pts = rng.normal(scale=size, size=(4, 3))
        inertia = sum(b["mass"] / 4 * (pt @ pt * np.eye(3) - np.outer(pt, pt)) for pt in pts)
        b["inertia"] = (0.5 * (inertia + inertia.T)).tolist()
    for row in d["dh"]:
        row["a"] = float(rng.normal(scale=0.05))
        row["theta_offset"] = float(rng.uniform(-np.pi, np.pi))
    return d


def make() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(SEED)
    vehicles = [default_dict()]
    vehicles.append(perturbed(vehicles[0], rng))
    out: dict[str, list] = {k: [] for k in ("veh_gravity", "veh_mass", "veh_com", "veh_inertia", "veh_dh", "xi", "nu",
                                            "u", "nu_dot", "nu_dot_in", "u_rnea", "M", "com_W", "hook_W")}
    for d in vehicles:
        out["veh_gravity"].append([d["gravity"]])
        out["veh_mass"].append([b["mass"] for b in d["bodies"]])
        out["veh_com"].append(np.ravel([b["com"] for b in d["bodies"]]))
        out["veh_inertia"].append(np.ravel([b["inertia"] for b in d["bodies"]]))
        out["veh_dh"].append(np.ravel([[r["alpha"], r["a"], r["d"], r["theta_offset"]] for r in d["dh"]]))
        model, data = pin_model.build(d)
        hook = model.getFrameId("hook")
        for k in range(N_STATES):
            q = np.roll(Rotation.random(random_state=rng).as_quat(), 1)
            xi = np.concatenate([rng.uniform(-5, 5, 3), q, rng.uniform(-2 * np.pi, 2 * np.pi, 2)])
            nu = rng.normal(scale=[3, 3, 3, 8, 8, 8, 15, 15])
            u = np.concatenate([rng.normal(size=2), [rng.uniform(0, 40)], rng.normal(scale=0.3, size=5)])
            nu_dot_in = rng.normal(scale=10.0, size=8)
            qp, _ = pin_model.to_pin(xi, nu)
            pin.forwardKinematics(model, data, qp)
            pin.updateFramePlacements(model, data)
            out["xi"].append(xi)
            out["nu"].append(nu)
            out["u"].append(u)
            out["nu_dot"].append(pin_model.aba(model, data, xi, nu, u))
            out["nu_dot_in"].append(nu_dot_in)
            out["u_rnea"].append(pin_model.rnea(model, data, xi, nu, nu_dot_in))
            out["M"].append(pin_model.mass_matrix_nu(model, data, xi).ravel())
            out["com_W"].append(np.ravel([data.oMi[i + 1].act(np.asarray(d["bodies"][i]["com"], float))
                                          for i in range(3)]))
            out["hook_W"].append(data.oMf[hook].translation.copy())
    return {k: np.asarray(v, dtype=np.float64) for k, v in out.items()}
