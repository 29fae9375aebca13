"""The two vehicles the dynamics and Euler-Lagrange reference vectors are computed
for: the default one, read straight from params.toml (so the vector modules do not
need the compiled aerohook core), and a perturbed one with an off-centre base CoM,
full inertia tensors and non-zero DH a / theta offsets. ``vehicle_rows`` appends the
veh_* rows the C tests copy into an ah_vehicle_t.
"""
from __future__ import annotations

import copy
import pathlib
import sys
from typing import Callable

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib  # type: ignore[no-redef]

TOML = pathlib.Path(__file__).resolve().parents[2] / "host" / "aerohook" / "data" / "params.toml"
VEHICLE_KEYS = ("veh_gravity", "veh_mass", "veh_com", "veh_inertia", "veh_dh")


def default_dict() -> dict:
    raw = tomllib.loads(TOML.read_text())
    return {"gravity": float(raw["gravity"]), "bodies": raw["bodies"], "dh": raw["arm"]["dh"]}


def perturbed(d: dict, rng: np.random.Generator,
              inertia: Callable[[dict, np.random.Generator], np.ndarray]) -> dict:
    """A copy of ``d`` with every CoM moved by ~3 cm, each inertia replaced by
    ``inertia(body, rng)`` (symmetrised) and random DH a / theta offsets."""
    d = copy.deepcopy(d)
    for b in d["bodies"]:
        b["com"] = list(np.asarray(b["com"], float) + rng.normal(scale=0.03, size=3))
        i_new = inertia(b, rng)
        b["inertia"] = (0.5 * (i_new + i_new.T)).tolist()
    for row in d["dh"]:
        row["a"] = float(rng.normal(scale=0.05))
        row["theta_offset"] = float(rng.uniform(-np.pi, np.pi))
    return d


def vehicle_rows(d: dict, out: dict[str, list]) -> None:
    out["veh_gravity"].append([d["gravity"]])
    out["veh_mass"].append([b["mass"] for b in d["bodies"]])
    out["veh_com"].append(np.ravel([b["com"] for b in d["bodies"]]))
    out["veh_inertia"].append(np.ravel([b["inertia"] for b in d["bodies"]]))
    out["veh_dh"].append(np.ravel([[r["alpha"], r["a"], r["d"], r["theta_offset"]] for r in d["dh"]]))
