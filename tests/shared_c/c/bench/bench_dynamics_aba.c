/* bench_dynamics_aba.c — cost of one call of the recursive dynamics (ah_aba,
 * ah_rnea, ah_mass_matrix), through the ah_vehicle_t entry points (which build the
 * model each call) and on a precomputed ah_dyn_model_t (what the plant and the
 * Python wrapper use). The vehicle holds SPEC section 4's default masses and
 * geometry; the cost does not depend on the values. */
#include "ah_bench.h"
#include "ah_test_vehicle.h"

#include "aerohook/ah_dynamics.h"
#include "aerohook/ah_kinematics.h"

#define REPS 7
#define CALLS 1000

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

    ah_test_spec_vehicle(&p);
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
