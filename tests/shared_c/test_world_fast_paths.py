"""The world step's own shortcuts against the plant's general paths they replace:

- a force at the hook, which the world maps itself as a force at a point (into the
  base's force and torque) plus the joint torques J_t^T R^T f, accelerates the vehicle
  exactly as ah_plant_eval's mapping through the transposed hook Jacobian
  (ah_hook_jacobian_nu, itself checked against finite differences in test_world.py);
- feet that cannot touch anything skip their kinematics: a tilted vehicle whose base
  is higher than a foot's reach is straight (|f_B|) but lower than the bound
  (|f_B|_1) still feels the foot's contact, with the spring-damper law computed
  here from the foot's depth."""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from aerohook.core.ffi import ffi, lib
from aerohook.sim.plant import PlantConfig
from aerohook.sim.world import World

from helpers.world_setup import P, W, balanced_throttle, fk_hook


def _state(w: World, xi: np.ndarray, nu: np.ndarray) -> None:
    w.set_state(xi, nu, rotor_w=600.0)


def _input(f_hook_W):
    """Hover throttle, small joint torques and the caller's hook force f_hook_W."""
    inp = ffi.new("ah_plant_input_t *")
    for k, u in enumerate(balanced_throttle(W)):
        inp.throttle[k] = float(u)
    inp.joint_cmd[0], inp.joint_cmd[1] = 0.02, -0.01
    for i in range(3):
        inp.f_hook_W[i] = float(f_hook_W[i])
    return inp


def _truth(w: World, f_hook_W) -> np.ndarray:
    """nu_dot of ah_world_truth with the caller's hook force f_hook_W."""
    inp = _input(f_hook_W)
    tr = ffi.new("ah_world_truth_t *")
    assert lib.ah_world_truth(w._w, inp, tr) == 0
    return np.array(list(tr.nu_dot))


def _plant_eval(w: World, f_hook_W) -> np.ndarray:
    """nu_dot of ah_plant_eval on the world's own vehicle, model and state (free flight:
    no contact force), the hook force through the transposed Jacobian."""
    cfg = ffi.new("ah_plant_config_t *", w._w.plant_cfg)
    assert cfg.hook_force == 1
    inp = _input(f_hook_W)
    ev = ffi.new("ah_plant_eval_t *")
    assert lib.ah_plant_eval(ffi.addressof(w._w[0], "vehicle"), ffi.addressof(w._w[0], "model_free"), cfg, inp,
                             ffi.addressof(w._w[0], "plant"), ev) == 0
    return np.array(list(ev.nu_dot))


def test_the_worlds_hook_force_mapping_equals_the_transposed_jacobian():
    rng = np.random.default_rng(3)
    for _ in range(5):
        w = World(P, PlantConfig(drag=False), pallet=False)
        q = Rotation.from_rotvec(rng.normal(0.0, 0.4, 3)).as_quat()
        xi = np.r_[rng.normal(0.0, 1.0, 2), 3.0, q[3], q[:3], rng.uniform(-1.0, 1.0, 2)]
        nu = rng.normal(0.0, 0.5, 8)
        _state(w, xi, nu)
        f = rng.normal(0.0, 2.0, 3)
        # the hook is far above the ground: nothing but f pulls on it
        assert fk_hook(w.xi)[2] > 1.0
        d_world = _truth(w, f) - _truth(w, np.zeros(3))
        d_plant = _plant_eval(w, f) - _plant_eval(w, np.zeros(3))
        assert np.abs(d_plant).max() > 0.1  # the force does something
        np.testing.assert_allclose(d_world, d_plant, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(_truth(w, f), _plant_eval(w, f), rtol=1e-10, atol=1e-10)


def test_a_tilted_foot_below_the_reach_bound_still_touches():
    w = World(P, PlantConfig(), pallet=False)
    feet = w.feet_B
    reach2 = np.linalg.norm(feet, axis=1).max()
    reach1 = np.abs(feet).sum(axis=1).max()
    tilt = Rotation.from_rotvec([0.35, 0.25, 0.0])
    # the lowest foot of the tilted vehicle 2 mm into the ground, the base higher than
    # the feet reach standing straight but within the L1 bound: the feet are evaluated
    z = -0.002 - tilt.apply(feet)[:, 2].min()
    assert -feet[:, 2].max() < z < reach1 and reach2 < reach1
    q = tilt.as_quat()
    _state(w, np.r_[0.0, 0.0, z, q[3], q[:3], 0.0, 0.0], np.zeros(8))
    tr = w.truth(throttle=(0.0, 0.0, 0.0, 0.0))
    foot_z = tilt.apply(feet)[:, 2] + z
    i = int(np.argmin(foot_z))
    depth = w.ground_z - foot_z[i]
    assert 0.0 < depth < 0.003
    k = P.to_dict()["landing_gear"]["stiffness"]
    f = tr.foot_force_W.reshape(4, 3)
    assert tr.foot_contact[i]
    np.testing.assert_allclose(f[i, 2], k * depth, rtol=1e-9)  # at rest: the spring alone
    for j in range(4):
        if foot_z[j] > w.ground_z:
            assert not tr.foot_contact[j] and not f[j].any()
