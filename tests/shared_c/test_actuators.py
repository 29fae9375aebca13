"""Actuator models (shared_c/src/flight/ah_actuators.c) against hand physics: rotor force and
moment sums about the CoM written out from s_i with numpy, the first-order lag
against exp(-t/T), the servo deadband of eqs 4.4/4.5, friction and joint limits,
each also checked where it enters the plant (u_B handed to the dynamics)."""
from __future__ import annotations

import numpy as np
import pytest

from aerohook.sim import actuators as A
from aerohook import params
from aerohook.sim.plant import Plant, PlantConfig

P = params.default()
D = P.to_dict()
R = D["rotors"]


def hand_wrench(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sum of f_i = [0, 0, k_t w_i^2] at s_i and yaw drag -d_i k_tau w_i^2 (SPEC 3), about the CoM."""
    f, m = np.zeros(3), np.zeros(3)
    for s, d, wi in zip(np.asarray(R["positions"]), R["spin"], w):
        fi = np.array([0.0, 0.0, R["k_t"] * wi**2])
        f += fi
        m += np.cross(s, fi) + np.array([0.0, 0.0, -d * R["k_tau"] * wi**2])
    return f, m


def test_rotor_wrench_matches_hand_sum_of_forces_and_moments():
    rng = np.random.default_rng(3)
    for _ in range(50):
        w = rng.uniform(0, 1200, 4)
        f, t = A.rotor_wrench(w)
        fh, th = hand_wrench(w)
        assert np.allclose(f, fh, rtol=1e-13, atol=1e-13)
        assert np.allclose(t, th, rtol=1e-12, atol=1e-15)


def test_equal_speeds_pitch_and_roll_because_rotors_sit_off_centre():
    # mean rotor position (-0.004, +0.002): equal thrust acts behind and left of the CoM
    w = np.full(4, 600.0)
    f, t = A.rotor_wrench(w)
    s_mean = np.asarray(R["positions"]).mean(axis=0)
    assert t[0] == pytest.approx(s_mean[1] * f[2], rel=1e-12) and t[0] > 0
    assert t[1] == pytest.approx(-s_mean[0] * f[2], rel=1e-12) and t[1] > 0
    assert abs(t[2]) < 1e-15  # two CCW and two CW at the same speed


def test_spin_directions_give_opposite_yaw():
    f, t_ccw = A.rotor_wrench([700.0, 700.0, 0.0, 0.0])  # rotors 1, 2 spin CCW
    f, t_cw = A.rotor_wrench([0.0, 0.0, 700.0, 700.0])
    assert t_ccw[2] < 0 < t_cw[2]
    assert t_ccw[2] == pytest.approx(-t_cw[2], rel=1e-12)


def test_throttle_speed_and_battery_scaling():
    u = np.array([10.0, 51.0, 73.5, 100.0])
    assert np.allclose(A.rotor_speed_cmd(u), R["k_r"] * u, rtol=1e-15)
    v = 0.9 * R["battery_nominal"]
    assert np.allclose(A.rotor_speed_cmd(u, battery_v=v), 0.9 * R["k_r"] * u, rtol=1e-14)
    assert np.allclose(A.throttle_for_speed(A.rotor_speed_cmd(u, v), v), u, rtol=1e-14)
    for bad in ([0, 0, 0, 100.1], [-1, 0, 0, 0], [0, np.nan, 0, 0]):
        with pytest.raises(ValueError):
            A.rotor_speed_cmd(bad)


def test_hover_at_51_percent_lifts_the_total_weight():
    # the k_t unit fix: 4 k_t (k_r 51)^2 ~ m g within 0.5 %
    f, _ = A.rotor_wrench(A.rotor_speed_cmd([51.0] * 4))
    assert f[2] == pytest.approx(P.total_mass * D["gravity"], rel=5e-3)


def test_rotor_lag_step_response_is_exp_minus_t_over_T():
    T = R["lag"]
    cmd = np.array([600.0, 450.0, 300.0, 0.0])
    w = np.zeros(4)
    for k in range(1, 91):
        w = A.rotor_lag_step(cmd, w, 1e-3)
        assert np.allclose(w, cmd * (1 - np.exp(-k * 1e-3 / T)), rtol=1e-12, atol=1e-9)
    assert np.allclose(A.rotor_lag_rate(cmd, np.zeros(4)), cmd / T)


def test_rotor_lag_inside_the_plant_rk4():
    # the plant integrates w_dot = (w_cmd - w) / T inside RK4: same exponential
    T = R["lag"]
    plant = Plant(config=PlantConfig(drag=False), xi=[0, 0, 5.0, 1, 0, 0, 0, 0, 0], rotor_w=0.0)
    u = 40.0
    for k in range(1, 61):
        plant.step([u] * 4, dt=1e-3)
        assert np.allclose(plant.rotor_w, R["k_r"] * u * (1 - np.exp(-k * 1e-3 / T)), rtol=5e-8)  # RK4 truncation
    # with the lag off the rotors follow the command at once
    plant = Plant(config=PlantConfig(rotor_lag=False), xi=[0, 0, 5.0, 1, 0, 0, 0, 0, 0])
    ev = plant.evaluate([u] * 4)
    assert ev["u_B"][2] == pytest.approx(4 * R["k_t"] * (R["k_r"] * u) ** 2, rel=1e-12)


def test_servo_deadband_eqs_4_4_and_4_5():
    km, iota = D["servo"]["k_m"], D["servo"]["iota"]
    i0 = -iota / km  # edge of the deadband
    for i in np.linspace(0, 0.99 * i0, 7):
        assert A.servo_torque(i) == 0.0 and A.servo_torque(-i) == 0.0
    for i in np.linspace(1.01 * i0, 1.2, 9):
        assert A.servo_torque(i) == pytest.approx(km * i + iota, rel=1e-14)   # eq 4.4
        assert A.servo_torque(-i) == pytest.approx(-(km * i + iota), rel=1e-14)
    assert A.servo_torque(0.5, deadband=False) == pytest.approx(km * 0.5)      # eq 3.39
    for tau in (-0.4, -0.01, 0.02, 0.7):
        assert A.servo_torque(A.servo_current(tau)) == pytest.approx(tau, rel=1e-13)


def test_servo_current_input_reaches_the_joint_through_the_plant():
    cfg = PlantConfig(joint_input="current", joint_friction=False, joint_limits=False)
    plant = Plant(config=cfg, xi=[0, 0, 1.0, 1, 0, 0, 0, 0.1, 0.2])
    km, iota = D["servo"]["k_m"], D["servo"]["iota"]
    ev = plant.evaluate([0.0] * 4, joint_cmd=[0.02, -0.3])
    assert ev["u_B"][6] == 0.0  # inside the deadband
    assert ev["u_B"][7] == pytest.approx(-(km * 0.3 + iota), rel=1e-14)


def test_joint_friction_opposes_motion_and_is_continuous():
    b, c = D["servo"]["viscous"], D["servo"]["coulomb"]
    for v in (0.3, 2.0, 10.0):
        assert A.joint_friction(v) < 0 < A.joint_friction(-v)
        assert A.joint_friction(v) == pytest.approx(-A.joint_friction(-v))
    assert A.joint_friction(20.0, v_eps=1e-3) == pytest.approx(-(b * 20.0 + c), rel=1e-12)
    vs = np.linspace(-0.05, 0.05, 201)
    tf = np.array([A.joint_friction(v) for v in vs])
    assert np.max(np.abs(np.diff(tf))) < 1e-4  # no jump at zero speed (RK4-friendly)


def test_joint_limit_spring_damper_holds_a_steady_push():
    # constant 0.1 N m on joint 1 into its upper stop: equilibrium penetration tau / k
    cfg = PlantConfig()
    plant = Plant(config=cfg, xi=[0, 0, 1.0, 1, 0, 0, 0, D["joints"]["max"][0] - 0.05, 0],
                  rotor_w=0.0)
    plant.step([0.0] * 4, joint_cmd=[0.1, 0.0], dt=1e-3, n=400)
    pen = plant.xi[7] - D["joints"]["max"][0]
    assert pen == pytest.approx(0.1 / cfg.limit_stiffness, rel=0.02)
    assert abs(plant.nu[6]) < 1e-3
    assert A.joint_limit_torque(0, 0.0, 5.0) == 0.0
    assert A.joint_limit_torque(1, D["joints"]["min"][1] - 0.01, 0.0) == pytest.approx(0.01 * cfg.limit_stiffness)
    # the damper never pulls a joint into its stop
    assert A.joint_limit_torque(0, D["joints"]["max"][0] + 1e-4, -5.0) == 0.0


def test_drag_is_minus_A_v_in_the_body_frame():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(5)
    a = np.diag(D["drag"]["linear"])
    for _ in range(20):
        q_xyzw = Rotation.random(random_state=rng).as_quat()
        v = rng.normal(size=3)
        q = np.r_[q_xyzw[3], q_xyzw[:3]]
        f = A.drag_body_force(q, v)
        assert np.allclose(f, Rotation.from_quat(q_xyzw).inv().apply(-a @ v), atol=1e-15)


def test_drag_terminal_velocity_in_the_plant():
    # a steady world-frame push F on the base (weight carried by f_ext as well): the
    # vehicle settles where drag balances it, v_x = F / A_x (eq 7.1), after ~5 M / A_x
    weight = P.total_mass * D["gravity"]
    a_x = D["drag"]["linear"][0]
    plant = Plant(config=PlantConfig(rotor_forces=False), xi=[0, 0, 5.0, 1, 0, 0, 0, 0, 0])
    plant.step([0.0] * 4, dt=1e-3, n=int(6 * P.total_mass / a_x / 1e-3), f_ext_W=[0.1, 0.0, weight])
    assert plant.nu[0] == pytest.approx(0.1 / a_x, rel=5e-3)
    assert abs(plant.nu[2]) < 1e-3


def test_battery_scaling_through_the_plant():
    v_n = R["battery_nominal"]
    cfg = PlantConfig(battery_scaling=True, rotor_lag=False)
    plant = Plant(config=cfg, xi=[0, 0, 5.0, 1, 0, 0, 0, 0, 0])
    full = plant.evaluate([50.0] * 4, battery_v=v_n)["u_B"][2]
    sag = plant.evaluate([50.0] * 4, battery_v=0.85 * v_n)["u_B"][2]
    assert sag / full == pytest.approx(0.85**2, rel=1e-12)  # thrust ~ (k_r V / V_n u)^2
    with pytest.raises(ValueError):
        plant.step([50.0] * 4, battery_v=0.0)
