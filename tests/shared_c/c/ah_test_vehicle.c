/* ah_test_vehicle.c — SPEC section 4 defaults for the C tests (see ah_test_vehicle.h). */
#include "ah_test_vehicle.h"

#include <string.h>

void ah_test_spec_vehicle(ah_vehicle_t *p)
{
    static const double mass[3] = {1.442, 0.119, 0.021};
    static const double com[9] = {0, 0, 0, 0, 0, 0.015, 0, 0.12, 0};
    static const double inertia[9] = {0.0162, 0.0171, 0.0330, 4.0e-5, 3.5e-5, 2.5e-5, 7.2e-5, 1.0e-6, 7.2e-5};
    /* rows: alpha_{i-1}, a_{i-1}, d_i (= -(l0 + l1), 0, -l2), theta offset */
    static const double dh[12] = {0, 0, -0.105, 0, -1.5707963267948966, 0, 0, 0, 1.5707963267948966, 0, -0.2, 0};
    /* (+-0.159, +-0.159, 0.035) minus the CoM offset (0.004, -0.002, 0), quad-X order 1 FR, 2 RL, 3 FL, 4 RR */
    static const double pos[12] = {0.155, -0.157, 0.035, -0.163, 0.161, 0.035,
                                   0.155, 0.161, 0.035, -0.163, -0.157, 0.035};
    static const double spin[4] = {1.0, 1.0, -1.0, -1.0};
    static const double cam_k[9] = {1764.6, 0, 1182.5, 0, 1764.6, 895.71, 0, 0, 1};
    int b, i;
    memset(p, 0, sizeof(*p));
    p->gravity = 9.80665;
    for (b = 0; b < 3; ++b) {
        p->bodies[b].mass = mass[b];
        for (i = 0; i < 3; ++i) p->bodies[b].com[i] = com[3 * b + i];
        for (i = 0; i < 9; ++i) p->bodies[b].inertia[i] = (i % 4 == 0) ? inertia[3 * b + i / 4] : 0.0;
        p->dh[b].alpha = dh[4 * b];
        p->dh[b].a = dh[4 * b + 1];
        p->dh[b].d = dh[4 * b + 2];
        p->dh[b].theta_offset = dh[4 * b + 3];
    }
    p->joint_min[0] = -3.14159;
    p->joint_max[0] = 3.14159;
    p->joint_min[1] = -2.0944;
    p->joint_max[1] = 2.0944;
    for (i = 0; i < 12; ++i) p->rotor_pos[i] = pos[i];
    for (i = 0; i < 4; ++i) p->rotor_spin[i] = spin[i];
    p->k_r = 11.783;
    p->k_t = 1.0738e-5;
    p->k_tau = 1.579e-7;
    p->rotor_lag = 0.03;
    p->battery_nominal = 16.0;
    p->esc_pulse_min_us = 1000.0;
    p->esc_pulse_max_us = 2000.0;
    p->drag_linear[0] = 0.10;
    p->drag_linear[1] = 0.10;
    p->drag_linear[2] = 0.15;
    p->servo_km = 1.402;
    p->servo_iota = -0.05;
    p->joint_viscous = 0.01;
    p->joint_coulomb = 0.02;
    p->encoder_counts = 4096.0;
    for (i = 0; i < 9; ++i) p->camera_K[i] = cam_k[i];
    p->camera_pos_B[0] = 0.05;
    p->camera_pos_B[2] = -0.04;
    p->camera_q_BC[1] = 1.0; /* optical axis along -z_B: 180 deg about x_B */
    p->gyro_noise_density = 6.632e-5;
    p->accel_noise_density = 6.865e-4;
    p->gyro_bias_walk = 1.0e-5;
    p->accel_bias_walk = 1.0e-4;
}

void ah_test_contact(ah_contact_params_t *c, double k, double d, double mu, double kt, double dt_)
{
    c->stiffness = k;
    c->damping = d;
    c->mu = mu;
    c->tangent_stiffness = kt;
    c->tangent_damping = dt_;
}

void ah_test_world_params(ah_world_params_t *wp)
{
    static const double feet[12] = {0.12, -0.12, -0.33, -0.12, 0.12, -0.33, 0.12, 0.12, -0.33, -0.12, -0.12, -0.33};
    int i;
    memset(wp, 0, sizeof(*wp));
    for (i = 0; i < 12; ++i) wp->feet_B[i] = feet[i];
    ah_test_contact(&wp->gear, 5000.0, 80.0, 0.6, 2000.0, 40.0);
    ah_test_contact(&wp->hook, 1000.0, 2.0, 0.4, 300.0, 1.0);
    ah_test_contact(&wp->pallet_ground, 2000.0, 10.0, 0.5, 500.0, 5.0);
    ah_test_contact(&wp->pallet_body, 5000.0, 80.0, 0.5, 2000.0, 40.0);
    wp->pallet_enabled = 1;
    wp->pallet_mass = 0.15;
    wp->pallet_size[0] = 0.2;
    wp->pallet_size[1] = 0.15;
    wp->pallet_size[2] = 0.08;
    wp->loop_width = 0.12;
    wp->loop_height = 0.08;
    wp->loop_depth = 0.04;
    wp->catch_speed = 0.02;
    for (i = 0; i < 3; ++i) wp->turb_length[i] = 5.0;
    wp->turb_airspeed_min = 1.0;
}
