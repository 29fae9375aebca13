"""The default vehicle and the set-up the world tests share (tests/shared_c/test_world*.py):
its constants, balanced throttles, parameter variants, the system energy, a numpy
forward kinematics of the hook and the hook's pass through the pallet's loop."""
from __future__ import annotations

import copy

import numpy as np
from scipy.spatial.transform import Rotation

from aerohook import dynamics, params
from aerohook.sim.plant import PlantConfig
from aerohook.sim.world import World

P = params.default()
D = P.to_dict()
G = D["gravity"]
M = P.total_mass
W = M * G
LG = D["landing_gear"]
PL = D["pallet"]
DT = 1e-3


def balanced_throttle(thrust_total: float) -> np.ndarray:
    """Per-rotor throttles giving thrust_total with zero roll, pitch and yaw torque."""
    r = D["rotors"]
    s = np.asarray(r["positions"], dtype=float)
    A = np.vstack([np.ones(4), s[:, 1], s[:, 0], np.asarray(r["spin"], dtype=float)])
    T = np.linalg.solve(A, [thrust_total, 0.0, 0.0, 0.0])
    assert np.all(T > 0)
    return np.sqrt(T / r["k_t"]) / r["k_r"]


def params_with(**sections) -> params.Params:
    d = copy.deepcopy(D)
    for sec, kv in sections.items():
        d[sec].update(kv)
    return params.Params.from_dict(d)


def energy(world: World, p: params.Params = P) -> float:
    """Kinetic (mass matrix) + gravitational + contact-spring energy."""
    xi, nu = world.xi, world.nu
    Mm = dynamics.mass_matrix(p, xi)
    k = dynamics.kinematics(p, xi)
    masses = np.array([b["mass"] for b in p["bodies"]])
    return 0.5 * nu @ Mm @ nu + G * masses @ k["com_W"][:, 2] + world.contact_energy()


def fk_hook(xi: np.ndarray) -> np.ndarray:
    """Hook position by the modified-DH chain of docs/conventions.md (numpy, scipy)."""
    q = xi[3:7] / np.linalg.norm(xi[3:7])
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
    T[:3, 3] = xi[:3]
    for i, row in enumerate(D["dh"]):
        th = (xi[7 + i] if i < 2 else 0.0) + row["theta_offset"]
        ca, sa, ct, st = np.cos(row["alpha"]), np.sin(row["alpha"]), np.cos(th), np.sin(th)
        T = T @ np.array([[ct, -st, 0, row["a"]], [st * ca, ct * ca, -sa, -sa * row["d"]],
                          [st * sa, ct * sa, ca, ca * row["d"]], [0, 0, 0, 1.0]])
    return T[:3, 3]


def pass_through_loop(x_offset: float, attachment: str = "rigid", cfg: PlantConfig | None = None):
    """Rotors off, an external lift holding the weight; the hook (arm hanging) sweeps
    along +y through the loop's plane at the loop's height while rising 5 cm/s."""
    w = World(P, cfg, seed=1, pallet_attachment=attachment)  # rotors stopped (throttle 0, rotor speed 0)
    w.set_pallet([x_offset, 0.0, 0.0])
    z_hook = PL["size"][2] + 0.3 * PL["loop_height"]
    z_base = z_hook - fk_hook(np.array([0, 0, 0, 1.0, 0, 0, 0, 0, 0]))[2]
    w.set_state([0, -0.1, z_base, 1, 0, 0, 0, 0, 0], [0, 0.2, 0.05, 0, 0, 0, 0, 0])
    events = []
    for _ in range(1000):
        lift = (M + (w.pallet_mass if w.pallet_carried else 0.0)) * G
        tr = w.step(DT, [0.0] * 4, f_ext_W=[0.0, 0.0, lift])
        if tr.pallet_event != "none":
            events.append((tr.pallet_event, tr.hook_W.copy()))
    return w, tr, events
