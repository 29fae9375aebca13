/* ah_bench.h — helpers for the shared_c benchmarks (tests/shared_c/c/bench/bench_*.c).
 * A benchmark times `reps` repeats of `calls` calls with ah_test_counter() and
 * prints the median per call: ns on the host, instructions on the Cortex-M7 under
 * qemu -icount shift=0. Benchmarks print figures only; they never fail. */
#ifndef AH_BENCH_H
#define AH_BENCH_H

#include "ah_test.h"

#define AH_BENCH_MAX_REPS 15

/* Median of n values (n <= AH_BENCH_MAX_REPS); sorts in place. */
double ah_bench_median(double *v, int n);
/* Prints "bench NAME: X UNIT per call (median of R x C calls)". */
void ah_bench_report(const char *name, double per_call, int reps, int calls);

#endif /* AH_BENCH_H */
