/* test_plant.c — ah_plant_step on the host and the Cortex-M7: hover at 51 % with the
 * arm hanging (the k_t unit check), the rotor lag inside RK4 against exp(-t/T), unit
 * quaternions after long rotations with both integrators, the semi-implicit and RK4
 * steps agreeing as dt shrinks, and bad input refused with the state untouched. */
#include "ah_test.h"
#include "ah_test_vehicle.h"

#include "aerohook/ah_plant.h"

static void input(ah_plant_input_t *in, double u)
{
    int i;
    for (i = 0; i < 4; ++i) in->throttle[i] = u;
    in->joint_cmd[0] = in->joint_cmd[1] = 0.0;
    in->battery_v = 0.0;
    for (i = 0; i < 3; ++i) in->f_ext_W[i] = in->tau_ext_W[i] = 0.0;
}

static int same_state(const ah_plant_state_t *a, const ah_plant_state_t *b)
{
    int i;
    for (i = 0; i < AH_NQ; ++i) if (a->xi[i] != b->xi[i]) return 0;
    for (i = 0; i < AH_NV; ++i) if (a->nu[i] != b->nu[i]) return 0;
    for (i = 0; i < 4; ++i) if (a->rotor_w[i] != b->rotor_w[i]) return 0;
    return a->t == b->t;
}

void ah_suite_plant(void)
{
    static ah_vehicle_t p;
    ah_dyn_model_t m;
    ah_plant_config_t cfg;
    ah_plant_state_t s, keep;
    ah_plant_input_t in;
    ah_plant_eval_t ev;
    double r0[3] = {0.0, 0.0, 0.5}, th0[2] = {0.0, 0.0};
    int k;

    ah_test_spec_vehicle(&p);
    AH_CHECK(ah_dyn_model_from_vehicle(&p, &m) == AH_OK);
    ah_plant_config_default(&cfg);

    /* hover: 51 % on every rotor, arm hanging, rotors at speed */
    ah_plant_state_init(&s, r0, th0, 11.783 * 51.0);
    input(&in, 51.0);
    AH_CHECK(ah_plant_eval(&p, &m, &cfg, &in, &s, &ev) == AH_OK);
    AH_CHECK_NEAR(ev.nu_dot[2], 0.0, 0.05);
    AH_CHECK_NEAR(ev.u_B[2], 4.0 * 1.0738e-5 * (11.783 * 51.0) * (11.783 * 51.0), 1e-9);

    /* rotor lag inside RK4: w(t) = w_cmd (1 - exp(-t / T)) */
    ah_plant_state_init(&s, r0, th0, 0.0);
    input(&in, 40.0);
    for (k = 0; k < 30; ++k) AH_CHECK(ah_plant_step(&p, &m, &cfg, &in, 1e-3, &s) == AH_OK);
    AH_CHECK_NEAR(s.rotor_w[0], 11.783 * 40.0 * (1.0 - exp(-1.0)), 1e-5); /* RK4: ~6e-9 relative */
    AH_CHECK_NEAR(s.t, 0.03, 1e-15);

    /* unit quaternion after a long tumble, both integrators */
    cfg.rotor_forces = 0;
    for (k = 0; k < 2; ++k) {
        double n2 = 0.0;
        int i;
        cfg.integrator = k ? AH_PLANT_SEMI_IMPLICIT : AH_PLANT_RK4;
        ah_plant_state_init(&s, r0, th0, 0.0);
        s.nu[3] = 3.0;
        s.nu[4] = -2.0;
        s.nu[5] = 5.0;
        AH_CHECK(ah_plant_run(&p, &m, &cfg, &in, 1e-3, 500, &s) == AH_OK);
        for (i = 3; i < 7; ++i) n2 += s.xi[i] * s.xi[i];
        AH_CHECK_NEAR(n2, 1.0, 1e-14);
    }

    /* semi-implicit converges to RK4 (first order): compare after 0.2 s at dt = 1e-4 */
    {
        ah_plant_state_t a, b;
        int i;
        cfg.rotor_forces = 1;
        cfg.integrator = AH_PLANT_RK4;
        th0[1] = 0.8;
        ah_plant_state_init(&a, r0, th0, 600.0);
        b = a;
        input(&in, 52.0);
        in.joint_cmd[1] = -0.02;
        AH_CHECK(ah_plant_run(&p, &m, &cfg, &in, 1e-3, 200, &a) == AH_OK);
        cfg.integrator = AH_PLANT_SEMI_IMPLICIT;
        AH_CHECK(ah_plant_run(&p, &m, &cfg, &in, 1e-4, 2000, &b) == AH_OK);
        for (i = 0; i < AH_NQ; ++i) AH_CHECK_NEAR(b.xi[i], a.xi[i], 2e-3);
        AH_CHECK(a.xi[8] < 0.7); /* the link swings down under gravity and torque */
    }

    /* bad input: refused, state untouched */
    cfg.integrator = AH_PLANT_RK4;
    ah_plant_state_init(&s, r0, th0, 600.0);
    keep = s;
    input(&in, 50.0);
    in.throttle[2] = NAN;
    AH_CHECK(ah_plant_step(&p, &m, &cfg, &in, 1e-3, &s) == AH_ERR_NONFINITE);
    in.throttle[2] = 100.5;
    AH_CHECK(ah_plant_step(&p, &m, &cfg, &in, 1e-3, &s) == AH_ERR_RANGE);
    in.throttle[2] = 50.0;
    AH_CHECK(ah_plant_step(&p, &m, &cfg, &in, 0.0, &s) == AH_ERR_RANGE);
    AH_CHECK(ah_plant_step(&p, &m, &cfg, &in, NAN, &s) == AH_ERR_NONFINITE);
    in.f_ext_W[1] = INFINITY;
    AH_CHECK(ah_plant_step(&p, &m, &cfg, &in, 1e-3, &s) == AH_ERR_NONFINITE);
    in.f_ext_W[1] = 0.0;
    cfg.integrator = 7;
    AH_CHECK(ah_plant_step(&p, &m, &cfg, &in, 1e-3, &s) == AH_ERR_ARG);
    cfg.integrator = AH_PLANT_RK4;
    cfg.battery_scaling = 1; /* needs a battery voltage > 0 */
    AH_CHECK(ah_plant_step(&p, &m, &cfg, &in, 1e-3, &s) == AH_ERR_RANGE);
    cfg.battery_scaling = 0;
    s.xi[3] = s.xi[4] = s.xi[5] = s.xi[6] = 0.0; /* zero quaternion */
    keep.xi[3] = 0.0;
    AH_CHECK(ah_plant_step(&p, &m, &cfg, &in, 1e-3, &s) == AH_ERR_SINGULAR);
    AH_CHECK(same_state(&s, &keep));
    AH_CHECK(ah_plant_step(NULL, &m, &cfg, &in, 1e-3, &s) == AH_ERR_ARG);
}
