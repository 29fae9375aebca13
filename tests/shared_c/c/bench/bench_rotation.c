/* bench_rotation.c — cost of one quaternion propagation (eq 3.16) and of one
 * 19x19 Cholesky factorization (the estimator's covariance square root). */
#include "ah_bench.h"

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

#define REPS 7

void ah_suite_rotation(void)
{
    static double a[19 * 19], l[19 * 19];
    double t[REPS], q[4] = {0.9, 0.1, -0.3, 0.2}, w[3] = {0.4, -1.2, 2.5}, out[4];
    volatile double sink = 0.0;
    int r, k, i, j;

    (void)ah_quat_normalize(q);
    for (r = 0; r < REPS; ++r) {
        unsigned long long t0 = ah_test_counter();
        for (k = 0; k < 1000; ++k) {
            ah_quat_propagate(q, w, 1e-3, out);
            q[0] = out[0]; q[1] = out[1]; q[2] = out[2]; q[3] = out[3];
        }
        t[r] = (double)(ah_test_counter() - t0) / 1000.0;
    }
    sink += q[0];
    ah_bench_report("ah_quat_propagate", ah_bench_median(t, REPS), REPS, 1000);

    /* SPD matrix: diagonally dominant with a smooth off-diagonal */
    for (i = 0; i < 19; ++i)
        for (j = 0; j < 19; ++j) a[i * 19 + j] = (i == j) ? 25.0 : 1.0 / (1.0 + (double)((i - j) * (i - j)));
    for (r = 0; r < REPS; ++r) {
        unsigned long long t0 = ah_test_counter();
        for (k = 0; k < 100; ++k) {
            for (i = 0; i < 19 * 19; ++i) l[i] = a[i];
            if (ah_chol(l, 19) != AH_OK) sink += 1.0;
        }
        t[r] = (double)(ah_test_counter() - t0) / 100.0;
    }
    /* the copy loop is part of the figure; measure it alone to subtract it */
    {
        double c[REPS];
        for (r = 0; r < REPS; ++r) {
            unsigned long long t0 = ah_test_counter();
            for (k = 0; k < 100; ++k) {
                for (i = 0; i < 19 * 19; ++i) l[i] = a[i];
                sink += l[k % 19];
            }
            c[r] = (double)(ah_test_counter() - t0) / 100.0;
        }
        ah_bench_report("ah_chol 19x19", ah_bench_median(t, REPS) - ah_bench_median(c, REPS), REPS, 100);
    }
    sink += l[0];
    (void)sink;
}
