/* ah_test.h — the tiny C test framework of shared_c's unit tests.
 *
 * The same test sources run on the host (gcc) and on the Cortex-M7 under qemu
 * (semihosting printf). Each file tests/shared_c/c/test_NAME.c defines
 * `void ah_suite_NAME(void)`; the Makefile generates the list of suites from the
 * file names, so adding a file is enough. Reference vectors come from generated
 * headers (build/vectors/ah_vectors_*.h, written by tests/vectors/write_c_headers.py
 * from scipy & co.), the same vectors the pytest suites check. */
#ifndef AH_TEST_H
#define AH_TEST_H

#include <math.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

extern int ah_test_passed;
extern int ah_test_failed;

void ah_test_fail(const char *file, int line, const char *what, double got, double want, double tol);
/* A monotonic counter for benchmarks: nanoseconds on the host; on the target,
 * SysTick ticks converted to instructions under `qemu -icount shift=0`. */
unsigned long long ah_test_counter(void);
/* "instructions" on the target, "ns" on the host */
const char *ah_test_counter_unit(void);

#define AH_CHECK(cond)                                                          \
    do {                                                                        \
        if (cond) ++ah_test_passed;                                             \
        else ah_test_fail(__FILE__, __LINE__, #cond, 0.0, 0.0, 0.0);            \
    } while (0)

/* |got - want| <= tol (absolute); NaN never passes. */
#define AH_CHECK_NEAR(got, want, tol)                                           \
    do {                                                                        \
        double ah_g_ = (got), ah_w_ = (want), ah_t_ = (tol);                    \
        if (fabs(ah_g_ - ah_w_) <= ah_t_) ++ah_test_passed;                     \
        else ah_test_fail(__FILE__, __LINE__, #got " ~ " #want, ah_g_, ah_w_, ah_t_); \
    } while (0)

/* Element-wise AH_CHECK_NEAR over n doubles. */
#define AH_CHECK_ARRAY_NEAR(got, want, n, tol)                                  \
    do {                                                                        \
        int ah_i_;                                                              \
        for (ah_i_ = 0; ah_i_ < (n); ++ah_i_) AH_CHECK_NEAR((got)[ah_i_], (want)[ah_i_], (tol)); \
    } while (0)

#ifdef __cplusplus
}
#endif
#endif /* AH_TEST_H */
