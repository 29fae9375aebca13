/* bench_plant.c — cost of one plant step (ah_plant_step): RK4 (four ABA calls plus
 * the rotor, drag, servo, friction and limit models) and the semi-implicit option
 * (one ABA call), hovering with the arm hanging. SPEC section 4 defaults; the cost
 * does not depend on the values. */
#include "ah_bench.h"

#include "aerohook/ah_plant.h"

#define REPS 7
#define STEPS 200

static void vehicle(ah_vehicle_t *p)
{
    static const double mass[3] = {1.442, 0.119, 0.021};
    static const double com[9] = {0, 0, 0, 0, 0, 0.015, 0, 0.12, 0};
    static const double inertia[9] = {0.0162, 0.0171, 0.0330, 4.0e-5, 3.5e-5, 2.5e-5, 7.2e-5, 1.0e-6, 7.2e-5};
    static const double dh[12] = {0, 0, -0.105, 0, -1.5707963267948966, 0, 0, 0, 1.5707963267948966, 0, -0.2, 0};
    static const double pos[12] = {0.155, -0.157, 0.035, -0.163, 0.161, 0.035,
                                   0.155, 0.161, 0.035, -0.163, -0.157, 0.035};
    static const double spin[4] = {1.0, 1.0, -1.0, -1.0};
    int b, i;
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
    for (i = 0; i < 3; ++i) p->drag_linear[i] = 0.1;
    p->servo_km = 1.402;
    p->servo_iota = -0.05;
    p->joint_viscous = 0.01;
    p->joint_coulomb = 0.02;
}

static double time_steps(const ah_vehicle_t *p, const ah_dyn_model_t *m, const ah_plant_config_t *cfg,
                         volatile double *sink)
{
    double t[REPS], r0[3] = {0.0, 0.0, 0.5}, th0[2] = {0.0, 0.3};
    ah_plant_input_t in;
    ah_plant_state_t s;
    int r, k, i;
    for (i = 0; i < 4; ++i) in.throttle[i] = 51.0;
    in.joint_cmd[0] = 0.01;
    in.joint_cmd[1] = -0.01;
    in.battery_v = 0.0;
    for (i = 0; i < 3; ++i) in.f_ext_W[i] = in.tau_ext_W[i] = 0.0;
    for (r = 0; r < REPS; ++r) {
        unsigned long long t0;
        ah_plant_state_init(&s, r0, th0, 600.0);
        t0 = ah_test_counter();
        for (k = 0; k < STEPS; ++k)
            if (ah_plant_step(p, m, cfg, &in, 1e-3, &s) != AH_OK) *sink += 1.0;
        t[r] = (double)(ah_test_counter() - t0) / STEPS;
        *sink += s.xi[2];
    }
    return ah_bench_median(t, REPS);
}

void ah_suite_plant(void)
{
    static ah_vehicle_t p; /* static: large for a Cortex-M stack */
    static ah_dyn_model_t m;
    ah_plant_config_t cfg;
    volatile double sink = 0.0;
    vehicle(&p);
    if (ah_dyn_model_from_vehicle(&p, &m) != AH_OK) sink += 1.0;
    ah_plant_config_default(&cfg);
    ah_bench_report("ah_plant_step RK4", time_steps(&p, &m, &cfg, &sink), REPS, STEPS);
    cfg.integrator = AH_PLANT_SEMI_IMPLICIT;
    ah_bench_report("ah_plant_step semi-implicit", time_steps(&p, &m, &cfg, &sink), REPS, STEPS);
    (void)sink;
}
