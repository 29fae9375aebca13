/* bench_world.c — cost of one world step (ah_world_step): the plant's RK4 with the
 * feet, hook and pallet contact and the wind evaluated at every stage, the anchor /
 * pallet / turbulence updates and the truth (one more right-hand side). Two cases:
 * standing on the four feet, and flying through turbulence. */
#include "ah_bench.h"

#include "aerohook/ah_world.h"

#include <string.h>

#define REPS 7
#define STEPS 200

/* SPEC section 4 defaults, written out independently of params.toml */
static void world_vehicle(ah_vehicle_t *p)
{
    static const double mass[3] = {1.442, 0.119, 0.021};
    static const double com[9] = {0, 0, 0, 0, 0, 0.015, 0, 0.12, 0};
    static const double inertia[9] = {0.0162, 0.0171, 0.0330, 4.0e-5, 3.5e-5, 2.5e-5, 7.2e-5, 1.0e-6, 7.2e-5};
    static const double dh[12] = {0, 0, -0.105, 0, -1.5707963267948966, 0, 0, 0, 1.5707963267948966, 0, -0.2, 0};
    static const double pos[12] = {0.155, -0.157, 0.035, -0.163, 0.161, 0.035,
                                   0.155, 0.161, 0.035, -0.163, -0.157, 0.035};
    static const double spin[4] = {1.0, 1.0, -1.0, -1.0};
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
    p->drag_linear[0] = 0.10;
    p->drag_linear[1] = 0.10;
    p->drag_linear[2] = 0.15;
    p->servo_km = 1.402;
    p->servo_iota = -0.05;
    p->joint_viscous = 0.01;
    p->joint_coulomb = 0.02;
    p->encoder_counts = 4096.0;
}

static void contact_params(ah_contact_params_t *c, double k, double d, double mu, double kt, double dt_)
{
    c->stiffness = k;
    c->damping = d;
    c->mu = mu;
    c->tangent_stiffness = kt;
    c->tangent_damping = dt_;
}

static void world_params(ah_world_params_t *wp)
{
    static const double feet[12] = {0.12, -0.12, -0.33, -0.12, 0.12, -0.33, 0.12, 0.12, -0.33, -0.12, -0.12, -0.33};
    int i;
    memset(wp, 0, sizeof(*wp));
    for (i = 0; i < 12; ++i) wp->feet_B[i] = feet[i];
    contact_params(&wp->gear, 5000.0, 80.0, 0.6, 2000.0, 40.0);
    contact_params(&wp->hook, 1000.0, 2.0, 0.4, 300.0, 1.0);
    contact_params(&wp->pallet_ground, 2000.0, 10.0, 0.5, 500.0, 5.0);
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

static double time_world(ah_world_t *w, const ah_plant_state_t *s0, const ah_plant_input_t *in,
                         volatile double *sink)
{
    static ah_world_truth_t tr;
    double t[REPS];
    int r, k;
    for (r = 0; r < REPS; ++r) {
        unsigned long long t0;
        if (ah_world_set_state(w, s0) != AH_OK) *sink += 1.0;
        t0 = ah_test_counter();
        for (k = 0; k < STEPS; ++k)
            if (ah_world_step(w, in, 1e-3, &tr) != AH_OK) *sink += 1.0;
        t[r] = (double)(ah_test_counter() - t0) / STEPS;
        *sink += tr.xi[2];
    }
    return ah_bench_median(t, REPS);
}

void ah_suite_world(void)
{
    static ah_vehicle_t p; /* static: large for a Cortex-M stack */
    static ah_world_params_t wp;
    static ah_world_t w;
    ah_plant_config_t cfg;
    ah_plant_input_t in;
    ah_plant_state_t s;
    double r0[3] = {0.0, 0.0, 0.33}, th[2] = {0.0, 0.0};
    volatile double sink = 0.0;
    int i;
    world_vehicle(&p);
    world_params(&wp);
    ah_plant_config_default(&cfg);
    memset(&in, 0, sizeof(in));
    if (ah_world_init(&w, &p, &cfg, &wp, 1u) != AH_OK) sink += 1.0;
    ah_plant_state_init(&s, r0, th, 0.0);
    ah_bench_report("ah_world_step standing on 4 feet", time_world(&w, &s, &in, &sink), REPS, STEPS);
    for (i = 0; i < 3; ++i) wp.turb_sigma[i] = 0.5;
    if (ah_world_init(&w, &p, &cfg, &wp, 1u) != AH_OK) sink += 1.0;
    r0[2] = 2.0;
    ah_plant_state_init(&s, r0, th, 600.0);
    for (i = 0; i < 4; ++i) in.throttle[i] = 51.0;
    ah_bench_report("ah_world_step flying, turbulence", time_world(&w, &s, &in, &sink), REPS, STEPS);
    (void)sink;
}
