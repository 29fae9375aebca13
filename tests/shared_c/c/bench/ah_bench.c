/* ah_bench.c — median and report helpers of the shared_c benchmarks. */
#include "ah_bench.h"

double ah_bench_median(double *v, int n)
{
    int i, j;
    for (i = 1; i < n; ++i) {
        double x = v[i];
        for (j = i - 1; j >= 0 && v[j] > x; --j) v[j + 1] = v[j];
        v[j + 1] = x;
    }
    return (n % 2) ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void ah_bench_report(const char *name, double per_call, int reps, int calls)
{
    printf("bench %-28s %12.1f %s per call (median of %d x %d calls)\n", name, per_call, ah_test_counter_unit(), reps,
           calls);
}
