/* bench_plant.c — cost of one plant step (ah_plant_step): RK4 (four ABA calls plus
 * the rotor, drag, servo, friction and limit models) and the semi-implicit option
 * (one ABA call), hovering with the arm hanging. SPEC section 4 defaults; the cost
 * does not depend on the values. */
#include "ah_bench.h"
#include "ah_test_vehicle.h"

#include "aerohook/ah_plant.h"

#define REPS 7
#define STEPS 200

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
    ah_test_spec_vehicle(&p);
    if (ah_dyn_model_from_vehicle(&p, &m) != AH_OK) sink += 1.0;
    ah_plant_config_default(&cfg);
    ah_bench_report("ah_plant_step RK4", time_steps(&p, &m, &cfg, &sink), REPS, STEPS);
    cfg.integrator = AH_PLANT_SEMI_IMPLICIT;
    ah_bench_report("ah_plant_step semi-implicit", time_steps(&p, &m, &cfg, &sink), REPS, STEPS);
    (void)sink;
}
