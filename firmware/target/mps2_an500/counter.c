/* counter.c — instruction counter for target benchmarks under qemu -icount shift=0.
 * SysTick ticks are calibrated once against a loop of known instruction count. */
#include "ah_test.h"

extern unsigned long long ah_target_ticks(void);

static double instructions_per_tick;

static void calibrate(void)
{
    /* 2 instructions per iteration (subs + bne), 200000 iterations */
    unsigned long long t0, t1;
    unsigned n = 200000u;
    t0 = ah_target_ticks();
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
    t1 = ah_target_ticks();
    instructions_per_tick = 400000.0 / (double)(t1 - t0);
}

unsigned long long ah_test_counter(void)
{
    if (instructions_per_tick == 0.0) calibrate();
    return (unsigned long long)((double)ah_target_ticks() * instructions_per_tick);
}

const char *ah_test_counter_unit(void) { return "instructions"; }
