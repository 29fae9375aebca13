/* ah_test_host.c — the host side of the counter used by benchmarks. */
#define _POSIX_C_SOURCE 199309L
#include <time.h>

#include "ah_test.h"

unsigned long long ah_test_counter(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (unsigned long long)ts.tv_sec * 1000000000ull + (unsigned long long)ts.tv_nsec;
}

const char *ah_test_counter_unit(void) { return "ns"; }
