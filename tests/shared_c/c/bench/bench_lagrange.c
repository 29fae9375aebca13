/* bench_lagrange.c — cost of the thesis's Euler-Lagrange model (ah_lagrange): one
 * constrained forward dynamics call (M and its exact derivatives in dual numbers,
 * the Christoffel C, g, a 9x9 Cholesky and the projection of eqs 3.76-3.79), the
 * inverse dynamics, M alone and M with dM, next to Featherstone's ABA on the same
 * state for the ratio. (The thesis's symbolic M and C took 24,000 and 249,000
 * operations.) The vehicle holds the default vehicle's masses and geometry; the
 * cost does not depend on the values. */
#include "ah_bench.h"
#include "ah_test_vehicle.h"

#include "aerohook/ah_dynamics.h"
#include "aerohook/ah_lagrange.h"

#define REPS 7
#define CALLS 200

/* COST = the median over REPS repeats of the time per call of CALLS calls of CALL;
 * VARY changes an input before each call (k: the call's index) so nothing is
 * hoisted, OUT is summed into sink so nothing is dropped */
#define TIME_CALLS(COST, VARY, CALL, OUT)                                    \
    do {                                                                     \
        for (r = 0; r < REPS; ++r) {                                         \
            unsigned long long t0 = ah_test_counter();                       \
            for (k = 0; k < CALLS; ++k) {                                    \
                VARY;                                                        \
                if ((CALL) != AH_OK) sink += 1.0;                            \
                sink += (OUT);                                               \
            }                                                                \
            t[r] = (double)(ah_test_counter() - t0) / CALLS;                 \
        }                                                                    \
        (COST) = ah_bench_median(t, REPS);                                   \
    } while (0)

void ah_suite_lagrange(void)
{
    static ah_vehicle_t p; /* static: the struct is large for a Cortex-M stack */
    static double M[81], dM[729];
    ah_dyn_model_t m;
    double t[REPS], fd_cost, aba_cost, cost;
    /* q = [0.9, 0.1, -0.3, 0.2] normalized; q_dot = 1/2 q (x) [0, omega] */
    double xi[9] = {0.1, -0.2, 1.5, 0.9, 0.1, -0.3, 0.2, 0.7, -1.1};
    double nu[8] = {0.5, -0.3, 0.2, 1.0, -2.0, 0.5, 3.0, -4.0}, u[8] = {0.1, -0.2, 15.0, 0.01, -0.02, 0.005, 0.05, -0.03};
    double xd[9], xdd[9], ub[8], nd[8], n2 = 0.0;
    volatile double sink = 0.0;
    int r, k, i;

    ah_test_spec_vehicle(&p);
    for (i = 3; i < 7; ++i) n2 += xi[i] * xi[i];
    for (i = 3; i < 7; ++i) xi[i] /= sqrt(n2);
    (void)ah_xi_dot_from_nu(xi, nu, xd);

    TIME_CALLS(fd_cost, u[6] = 0.05 + 1e-9 * (double)k, ah_lagrange_fd(&p, 1.0, xi, xd, u, xdd), xdd[8]);
    ah_bench_report("ah_lagrange_fd", fd_cost, REPS, CALLS);
    TIME_CALLS(cost, xdd[6] = 1e-9 * (double)k, ah_lagrange_id(&p, 1.0, xi, xd, xdd, ub), ub[7]);
    ah_bench_report("ah_lagrange_id", cost, REPS, CALLS);
    TIME_CALLS(cost, xi[8] = -1.1 + 1e-9 * (double)k, ah_lagrange_mass_deriv(&p, 1.0, xi, M, dM), dM[728]);
    ah_bench_report("ah_lagrange_mass_deriv (M,dM)", cost, REPS, CALLS);
    TIME_CALLS(cost, xi[8] = -1.1 + 1e-9 * (double)k, ah_lagrange_mass(&p, 1.0, xi, M), M[80]);
    ah_bench_report("ah_lagrange_mass", cost, REPS, CALLS);

    /* the recursive ABA on the same state, for the ratio */
    if (ah_dyn_model_from_vehicle(&p, &m) != AH_OK) sink += 1.0;
    TIME_CALLS(aba_cost, u[6] = 0.05 + 1e-9 * (double)k, ah_aba_md(&m, xi, nu, u, nd), nd[7]);
    ah_bench_report("ah_aba_md (same state)", aba_cost, REPS, CALLS);
    printf("bench ah_lagrange_fd / ah_aba_md            %12.2f x\n", fd_cost / aba_cost);
    (void)sink;
}
