"""Rotation reference vectors from scipy.spatial.transform.Rotation (quaternions
converted from scipy's [x, y, z, w] to our [w, x, y, z])."""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

N = 40
SEED = 20261213


def wxyz(r: Rotation) -> np.ndarray:
    return np.roll(r.as_quat(), 1, axis=-1)


def modified_dh(alpha: float, a: float, d: float, theta: float) -> np.ndarray:
    """Rot_x(alpha) Trans_x(a) Rot_z(theta) Trans_z(d), built from scipy rotations."""
    def hom(rot: Rotation | None = None, trans=(0.0, 0.0, 0.0)) -> np.ndarray:
        t = np.eye(4)
        if rot is not None:
            t[:3, :3] = rot.as_matrix()
        t[:3, 3] = trans
        return t
    return (hom(Rotation.from_euler("x", alpha)) @ hom(trans=(a, 0, 0))
            @ hom(Rotation.from_euler("z", theta)) @ hom(trans=(0, 0, d)))


def make() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(SEED)
    rp = Rotation.random(N, random_state=rng)
    rq = Rotation.random(N, random_state=rng)
    v = rng.normal(size=(N, 3))
    # rotation vectors of every size: tiny, moderate, close to pi
    angles = np.concatenate([np.logspace(-9, -1, N // 4), rng.uniform(0.1, 3.0, N - N // 2),
                             np.pi - np.logspace(-7, -2, N // 4)])
    axes = rng.normal(size=(N, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    rv = axes * angles[:, None]
    omega = rng.normal(scale=3.0, size=(N, 3))
    dt = np.full(N, 0.01)
    dt[:4] = [1e-3, 0.1, 0.5, 1.0]
    # error rotations up to 170 deg for the generalized Rodrigues parameters
    grp_angles = rng.uniform(0.0, np.deg2rad(170.0), N)
    grp_axes = rng.normal(size=(N, 3))
    grp_axes /= np.linalg.norm(grp_axes, axis=1, keepdims=True)
    grp_rv = grp_axes * grp_angles[:, None]
    grp_q = wxyz(Rotation.from_rotvec(grp_rv))
    # GRP with (a, f) = (1, 4): 4 tan(angle/4) axis = 4 * scipy's MRP;
    # with (a, f) = (0, 2): 2 tan(angle/2) axis (the Gibbs vector, doubled)
    mrp4 = 4.0 * Rotation.from_rotvec(grp_rv).as_mrp()
    gibbs2 = 2.0 * np.tan(grp_angles / 2.0)[:, None] * grp_axes
    dh_in = np.column_stack([rng.uniform(-np.pi, np.pi, N), rng.uniform(-0.3, 0.3, N),
                             rng.uniform(-0.3, 0.3, N), rng.uniform(-np.pi, np.pi, N)])
    dh_T = np.array([modified_dh(*row) for row in dh_in])
    return {
        "p": wxyz(rp),
        "q": wxyz(rq),
        "pq": wxyz(rp * rq),
        "v": v,
        "qv": rq.apply(v),
        "R": rq.as_matrix(),
        "rv": rv,
        "q_rv": wxyz(Rotation.from_rotvec(rv)),
        "omega": omega,
        "dt": dt,
        "q_prop": wxyz(rq * Rotation.from_rotvec(omega * dt[:, None])),
        "grp_q": grp_q,
        "grp_a1f4": mrp4,
        "grp_a0f2": gibbs2,
        "dh_in": dh_in,
        "dh_T": dh_T,
    }
