"""The pallet as an obstacle in the simulated world (shared_c ah_contact_box), checked
against physical laws with the reference quantities computed HERE: standing on it rests
on its top; a foot pushed into a side is pushed out horizontally; the hook dropped on
the top stays on it and swept into a side does not pass through; a drop onto it never
creates energy; carried, it is no obstacle, and the truth fields read the C struct."""
from __future__ import annotations

import copy

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook import params
from aerohook.sim.plant import PlantConfig
from aerohook.sim.world import PALLET_CONTACT_HOOK, World

from helpers.world_setup import D, DT, G, LG, M, P, PL, W, energy, fk_hook, params_with, pass_through_loop


K_BODY = PL["body_stiffness"]
K_HOOK = LG["hook_stiffness"]


def pallet_frame(yaw: float) -> np.ndarray:
    """Columns x_P, y_P, z_P in {W} (scipy)."""
    return Rotation.from_euler("z", yaw).as_matrix()


def test_standing_on_the_pallet_rests_on_its_top():
    # a pallet large enough for the feet, turned, 5 cm off centre (the hanging hook, 25 mm
    # above the top, stays out of the loop's capture volume: a bounce there would catch it)
    w = World(params_with(pallet=dict(size=[0.45, 0.45, 0.08])), seed=0, pallet_pos=(0.02, 0.05, 0.0),
              pallet_yaw=0.3)
    top = 0.08
    z_feet = -float(np.min(w.feet_B[:, 2]))
    w.set_state([0, 0, top + z_feet, 1, 0, 0, 0, 0, 0])
    tr = w.step(DT, [0.0] * 4, n=2000)
    assert tr.pallet_contact == 0b1111 and tr.pallet_foot_contact.all() and not tr.pallet_hook_contact
    sag = W / (4.0 * K_BODY)  # four body springs in parallel carry the weight
    assert tr.xi[2] - z_feet == pytest.approx(top - sag, abs=1e-6)  # the brief's 1 mm, met by far
    assert np.allclose(tr.pallet_body_force_W, [0.0, 0.0, W], rtol=1e-6, atol=1e-9)  # (the brief: 1 %)
    assert not tr.foot_contact.any() and np.allclose(tr.contact_force_W, 0.0)  # nothing on the ground
    assert np.allclose(tr.nu, 0.0, atol=1e-9) and np.linalg.norm(tr.xi[:2]) < 1e-9
    assert not tr.pallet_carried and w.n_catches == 0
    assert np.array_equal(tr.pallet_pos_W, [0.02, 0.05, 0.0]) and tr.pallet_yaw == 0.3  # it stays put


def test_a_foot_pushed_into_the_side_is_pushed_out_horizontally():
    yaw, depth = 0.4, 0.003
    Rp = pallet_frame(yaw)
    foot0 = np.array(LG["feet"][0][:2])
    # foot 0 at x_P = -(size_x/2 - 3 mm), y_P = 0, mid height; the weight held by an external lift
    centre = foot0 + (0.5 * PL["size"][0] - depth) * Rp[:2, 0]
    w = World(P, seed=0, pallet_pos=(*centre, 0.0), pallet_yaw=yaw)
    z_feet = -LG["feet"][0][2]
    w.set_state([0, 0, z_feet + 0.5 * PL["size"][2], 1, 0, 0, 0, 0, 0])
    tr = w.truth()
    assert tr.pallet_contact == 0b0001 and tr.pallet_foot_contact.tolist() == [True, False, False, False]
    assert np.allclose(tr.pallet_body_force_W, -K_BODY * depth * Rp[:, 0], atol=1e-9)  # along -x_P, k d
    out, impulse = [], np.zeros(3)
    for _ in range(200):
        tr = w.step(DT, [0.0] * 4, f_ext_W=[0, 0, W])
        out.append(tr.pallet_contact)
        impulse += tr.pallet_body_force_W * DT
    assert tr.pallet_contact == 0 and out[0] == 1
    assert tr.nu[:3] @ Rp[:, 0] < -0.01  # moving away along -x_P
    # the push is along the side's outward normal (exact at the start, above); while the
    # vehicle tilts away, the foot slides on the side: friction, inside the Coulomb cone
    n = -Rp[:, 0]
    i_n = impulse @ n
    assert i_n > 0 and np.linalg.norm(impulse - i_n * n) <= PL["body_mu"] * i_n * (1 + 1e-9)
    foot_W = w.xi[:3] + Rotation.from_quat(np.roll(w.xi[3:7], -1)).as_matrix() @ w.feet_B[0]
    assert (foot_W[:2] - centre) @ Rp[:2, 0] < -0.5 * PL["size"][0]  # outside the side now


def test_hook_dropped_on_the_top_stays_on_it():
    # arm tilted 0.5 rad: the hook hangs 9.6 cm behind the base; a small pallet under it
    # (hook at x_P = 1 cm, y_P = 3 cm: beside the loop), the feet land beside it
    size = [0.1, 0.1, 0.06]
    xi0 = np.array([0, 0, 0, 1.0, 0, 0, 0, 0, 0.5])
    hook0 = fk_hook(xi0)
    centre = hook0[:2] - [0.01, 0.03]
    w = World(params_with(pallet=dict(size=size)), seed=0, pallet_pos=(*centre, 0.0))
    w.set_state([0, 0, size[2] + 0.02 - hook0[2], 1, 0, 0, 0, 0, 0.5])  # hook 2 cm above the top
    lowest, touched = 1.0, False
    for _ in range(3000):
        tr = w.step(DT, [0.0] * 4)
        lowest = min(lowest, tr.hook_W[2])
        touched |= tr.pallet_hook_contact
    assert touched and tr.pallet_contact == PALLET_CONTACT_HOOK and tr.foot_contact.all()
    fn = tr.pallet_body_force_W[2]
    assert fn > 0.01
    assert tr.hook_W[2] == pytest.approx(size[2] - fn / K_HOOK, abs=1e-6)  # at rest on its spring
    assert lowest > size[2] - 0.01  # never through the top (~6 mm at the impact on the soft hook spring)
    assert np.all(np.abs(tr.hook_W[:2] - centre) < 0.05) and w.n_catches == 0


def test_hook_swept_into_the_side_does_not_pass_through():
    # like pass_through_loop, but at half the pallet's height: the body stops the hook
    w = World(P, PlantConfig(drag=False), seed=1)
    w.set_pallet([0.0, 0.0, 0.0])
    z_hook = 0.5 * PL["size"][2]
    z_base = z_hook - fk_hook(np.array([0, 0, 0, 1.0, 0, 0, 0, 0, 0]))[2]
    w.set_state([0, -0.12, z_base, 1, 0, 0, 0, 0, 0], [0, 0.2, 0.0, 0, 0, 0, 0, 0])
    deepest, touched, half = 0.0, 0, 0.5 * np.asarray(PL["size"][:2])
    for _ in range(800):
        tr = w.step(DT, [0.0] * 4, f_ext_W=[0, 0, W])
        h = tr.hook_W
        if abs(h[0]) < half[0] and abs(h[1]) < half[1] and 0.0 < h[2] < PL["size"][2]:
            deepest = max(deepest, h[1] + half[1])
        touched += tr.pallet_hook_contact
        assert not tr.pallet_foot_contact.any()
    assert touched > 0 and deepest < 0.01 and w.n_catches == 0
    assert tr.hook_W[1] < -half[1] + 0.01  # still on the near side


def test_drop_onto_the_pallet_dissipates_energy():
    cfg = PlantConfig.rigid(rotor_forces=False)  # only the contact dissipates
    w = World(params_with(pallet=dict(size=[0.45, 0.45, 0.08])), cfg, seed=0, pallet_pos=(0.0, 0.05, 0.0))
    w.set_state([0, 0, 0.08 + 0.05 - float(np.min(w.feet_B[:, 2])), 1, 0, 0, 0, 0, 0])
    es = [energy(w)]
    for _ in range(400):
        tr = w.step(DT, [0.0] * 4, n=2)
        es.append(energy(w))
    es = np.array(es)
    assert tr.pallet_foot_contact.all() and w.n_catches == 0
    assert np.all(np.diff(es) < 1e-6), "the pallet's body created energy"
    assert es[-1] < es[0] - 0.5 * M * G * 0.05 * 0.5


def test_carried_pallet_is_no_obstacle_and_truth_fields_read_the_c_struct():
    w, tr, _ = pass_through_loop(0.0)
    assert tr.pallet_carried and tr.pallet_contact == 0 and not np.any(tr.pallet_body_force_W)
    # the Python fields are the C struct's (offsets from cffi, not a hand-kept layout)
    ctr = w._tr
    assert tr.pallet_contact == ctr.pallet_contact and list(tr.pallet_body_force_W) == list(ctr.pallet_body_force_W)
    assert PALLET_CONTACT_HOOK == 16
    with pytest.raises(ValueError):
        World(params_with(pallet=dict(body_stiffness=0.0)))
    with pytest.raises(ValueError):
        World(params_with(pallet=dict(body_mu=float("nan"))))
    d = copy.deepcopy(D)
    del d["pallet"]["body_damping"]
    with pytest.raises(ValueError, match="body_damping"):
        World(params.Params.from_dict(d))
