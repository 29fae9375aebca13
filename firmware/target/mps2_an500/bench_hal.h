// bench_hal.h — the two HAL calls the qemu benchmark images (app_cycle,
// sensor_cycle) need, written once: micros() reads a clock the benchmark advances
// itself (under -icount no timer runs in step with the code), debug_write() goes to
// semihosting stdout. Include it in exactly one translation unit per image.
#ifndef AH_TARGET_BENCH_HAL_H
#define AH_TARGET_BENCH_HAL_H

#include <cstdint>
#include <cstdio>

#include "hal/hal.h"

extern "C" unsigned long long ah_test_counter(void);

namespace ah::bench {
inline uint32_t g_now_us = 0;  // the benchmark's simulated time [us]
}  // namespace ah::bench

namespace ah::hal {
uint32_t micros() { return ah::bench::g_now_us; }
void debug_write(const char *text) { std::fputs(text, stdout); }
}  // namespace ah::hal

#endif  // AH_TARGET_BENCH_HAL_H
