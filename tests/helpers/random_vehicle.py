"""Vehicles other than the default for tests that must not lean on its zeros: other
masses, off-centre CoMs, rotated principal axes (products of inertia, exactly
symmetric) and other DH lengths and offsets; with twist, arbitrary DH twists too."""
from __future__ import annotations

import copy

import numpy as np
from scipy.spatial.transform import Rotation


def random_vehicle(base: dict, rng: np.random.Generator, twist: bool = False) -> dict:
    d = copy.deepcopy(base)
    for b in d["bodies"]:
        b["mass"] *= rng.uniform(0.5, 2.0)
        b["com"] = list(np.asarray(b["com"]) + rng.normal(scale=0.03, size=3))
        i1, i2 = np.trace(b["inertia"]) / 3.0 * rng.uniform(0.5, 1.5, 2)
        i3 = rng.uniform(abs(i1 - i2), i1 + i2)  # principal moments obey the triangle inequality
        r = Rotation.random(random_state=rng).as_matrix()
        inertia = r @ np.diag([i1, i2, i3]) @ r.T
        b["inertia"] = (0.5 * (inertia + inertia.T)).tolist()  # exactly symmetric
    for row in d["dh"]:
        row["a"] = float(rng.uniform(-0.1, 0.1))
        row["d"] = float(row["d"] + rng.uniform(-0.03, 0.03))
        row["theta_offset"] = float(rng.uniform(-np.pi, np.pi))
        if twist:
            row["alpha"] = float(rng.uniform(-np.pi, np.pi))
    return d
