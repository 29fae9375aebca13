/* bench_dynamics_aba.c — cost of one call of the recursive dynamics (ah_aba,
 * ah_rnea, ah_mass_matrix), through the ah_vehicle_t entry points (which build the
 * model each call) and on a precomputed ah_dyn_model_t (what the plant and the
 * Python wrapper use). The vehicle holds SPEC section 4's default masses and
 * geometry; the cost does not depend on the values. */
#include "ah_bench.h"

#include "aerohook/ah_dynamics.h"
#include "aerohook/ah_kinematics.h"

#define REPS 7
#define CALLS 1000

static void default_vehicle(ah_vehicle_t *p)
{
    static const double mass[3] = {1.442, 0.119, 0.021};
    static const double com[9] = {0, 0, 0, 0, 0, 0.015, 0, 0.12, 0};
    static const double inertia[9] = {0.0162, 0.0171, 0.0330, 4.0e-5, 3.5e-5, 2.5e-5, 7.2e-5, 1.0e-6, 7.2e-5};
    static const double dh[12] = {0, 0, -0.105, 0, -1.5707963267948966, 0, 0, 0, 1.5707963267948966, 0, -0.2, 0};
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
}

void ah_suite_dynamics_aba(void)
{
    static ah_vehicle_t p; /* static: the struct is large for a Cortex-M stack */
    ah_dyn_model_t m;
    ah_kin_t kin;
    double t[REPS], xi[9] = {0.1, -0.2, 1.5, 0.9, 0.1, -0.3, 0.2, 0.7, -1.1};
    double nu[8] = {0.5, -0.3, 0.2, 1.0, -2.0, 0.5, 3.0, -4.0}, u[8] = {0.1, -0.2, 15.0, 0.01, -0.02, 0.005, 0.05, -0.03};
    double nd[8], ub[8], M[64];
    volatile double sink = 0.0;
    int r, k, st = 0;

    default_vehicle(&p);
    st |= ah_dyn_model_from_vehicle(&p, &m);

#define AH_BENCH_LOOP(label, call, out0)                                      \
    for (r = 0; r < REPS; ++r) {                                              \
        unsigned long long t0 = ah_test_counter();                            \
        for (k = 0; k < CALLS; ++k) {                                         \
            st |= (call);                                                     \
            xi[8] += 1e-9 * (out0); /* a data dependency between calls */     \
        }                                                                     \
        t[r] = (double)(ah_test_counter() - t0) / (double)CALLS;              \
    }                                                                         \
    ah_bench_report(label, ah_bench_median(t, REPS), REPS, CALLS)

    AH_BENCH_LOOP("ah_aba", ah_aba(&p, xi, nu, u, nd), nd[7]);
    AH_BENCH_LOOP("ah_aba_md", ah_aba_md(&m, xi, nu, u, nd), nd[7]);
    AH_BENCH_LOOP("ah_rnea", ah_rnea(&p, xi, nu, nd, ub), ub[7]);
    AH_BENCH_LOOP("ah_rnea_md", ah_rnea_md(&m, xi, nu, nd, ub), ub[7]);
    AH_BENCH_LOOP("ah_mass_matrix", ah_mass_matrix(&p, xi, M), M[63]);
    AH_BENCH_LOOP("ah_mass_matrix_md", ah_mass_matrix_md(&m, xi, M), M[63]);
    AH_BENCH_LOOP("ah_kinematics", ah_kinematics(&p, xi, &kin), kin.hook_W[0]);
#undef AH_BENCH_LOOP
    sink += nd[0] + ub[0] + M[0] + (double)st;
    (void)sink;
}
