/* bench_control.c — cost of one control cycle of the manipulator-aware controller
 * (ah_uam_step: arm trajectory + position loop + rate loop + joint PD + RNEA
 * feed-forward + allocation + goal currents), with the feed-forward on and off, and
 * of its parts (RNEA alone, allocation alone, the rigid position + attitude loops).
 * A hovering, moving state (arm swinging, base turning) so every branch runs; SPEC
 * section 4 defaults. The cost hardly depends on the values. */
#include <string.h>

#include "ah_bench.h"
#include "ah_test_vehicle.h"

#include "aerohook/ah_uam_ctrl.h"

#define REPS 7
#define CALLS 200
#define DT 0.002

static const double XI[9] = {0.1, -0.05, 1.0, 0.99875, 0.02, -0.03, 0.03, 0.6, 0.4};
static const double NU[8] = {0.2, -0.1, 0.05, 0.1, -0.2, 0.3, 0.8, -0.6};

static void setpoint(ah_uam_setpoint_t *sp)
{
    int i;
    for (i = 0; i < 3; ++i) sp->p[i] = sp->v[i] = sp->a[i] = 0.0;
    sp->p[2] = 1.0;
    sp->yaw = 0.2;
    sp->joint_target[0] = 1.5;
    sp->joint_target[1] = -1.0;
}

static double time_uam(const ah_uam_ctrl_t *c, volatile double *sink)
{
    static ah_uam_state_t s;
    ah_uam_setpoint_t sp;
    ah_uam_output_t out;
    double t[REPS];
    int r, k;
    setpoint(&sp);
    for (r = 0; r < REPS; ++r) {
        unsigned long long t0;
        ah_uam_reset(&s);
        t0 = ah_test_counter();
        for (k = 0; k < CALLS; ++k)
            if (ah_uam_step(c, &s, &sp, XI, NU, DT, 15.5, &out) != AH_OK) *sink += 1.0;
        t[r] = (double)(ah_test_counter() - t0) / CALLS;
        *sink += out.throttle[0];
    }
    return ah_bench_median(t, REPS);
}

static double time_rnea(const ah_uam_ctrl_t *c, volatile double *sink)
{
    double t[REPS], nd[8] = {0.1, 0.2, 0.3, 1.0, -2.0, 0.5, 3.0, -4.0}, u[8];
    int r, k;
    for (r = 0; r < REPS; ++r) {
        unsigned long long t0 = ah_test_counter();
        for (k = 0; k < CALLS; ++k)
            if (ah_rnea_md(&c->model, XI, NU, nd, u) != AH_OK) *sink += 1.0;
        t[r] = (double)(ah_test_counter() - t0) / CALLS;
        *sink += u[2];
    }
    return ah_bench_median(t, REPS);
}

static double time_alloc(const ah_uam_ctrl_t *c, volatile double *sink)
{
    double t[REPS], w[4] = {15.5, 0.05, -0.08, 0.02};
    ah_alloc_result_t res;
    int r, k;
    for (r = 0; r < REPS; ++r) {
        unsigned long long t0 = ah_test_counter();
        for (k = 0; k < CALLS; ++k)
            if (ah_alloc_solve(&c->alloc, w, 15.5, &res) != AH_OK) *sink += 1.0;
        t[r] = (double)(ah_test_counter() - t0) / CALLS;
        *sink += res.u[0];
    }
    return ah_bench_median(t, REPS);
}

static double time_rigid_loops(const ah_uam_ctrl_t *c, volatile double *sink)
{
    static ah_ctrl_state_t s;
    ah_ctrl_pos_setpoint_t sp;
    double t[REPS], thrust = 0.0, q_des[4], tau[3];
    int r, k, i;
    for (i = 0; i < 3; ++i) sp.p[i] = sp.v[i] = sp.a[i] = 0.0;
    sp.yaw = 0.2;
    for (r = 0; r < REPS; ++r) {
        unsigned long long t0;
        ah_ctrl_reset(&s);
        t0 = ah_test_counter();
        for (k = 0; k < CALLS; ++k) {
            if (ah_ctrl_position(&c->base, &s, &sp, XI, NU, XI + 3, DT, 0, &thrust, q_des) != AH_OK) *sink += 1.0;
            if (ah_ctrl_attitude(&c->base, &s, XI + 3, q_des, NU + 3, NULL, DT, 0, tau) != AH_OK) *sink += 1.0;
        }
        t[r] = (double)(ah_test_counter() - t0) / CALLS;
        *sink += thrust + tau[0];
    }
    return ah_bench_median(t, REPS);
}

void ah_suite_control(void)
{
    static ah_vehicle_t p; /* static: large for a Cortex-M stack */
    static ah_uam_ctrl_t c;
    volatile double sink = 0.0;
    ah_test_spec_vehicle(&p);
    if (ah_uam_init(&c, &p) != AH_OK) {
        printf("bench control: ah_uam_init failed\n");
        return;
    }
    ah_bench_report("ah_uam_step (full cycle, ff)", time_uam(&c, &sink), REPS, CALLS);
    c.ff = 0;
    ah_bench_report("ah_uam_step (ff off)", time_uam(&c, &sink), REPS, CALLS);
    c.ff = AH_UAM_FF_BASE | AH_UAM_FF_JOINT;
    ah_bench_report("  ah_rnea_md", time_rnea(&c, &sink), REPS, CALLS);
    ah_bench_report("  ah_alloc_solve", time_alloc(&c, &sink), REPS, CALLS);
    ah_bench_report("  ah_ctrl_position+attitude", time_rigid_loops(&c, &sink), REPS, CALLS);
    (void)sink;
}
