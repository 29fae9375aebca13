// sim_time.cpp — the host library's clock (hal::micros) and console. The clock is
// simulated: it moves only when Python advances it or when a simulated bus
// transfer consumes time, so every timeout is measured in sim time.
#include <cstdint>
#include <cstdio>

#include "hal/hal.h"
#include "sim_hal.h"

namespace {
uint32_t g_sim_us = 0;
}

namespace ah::hal {
uint32_t micros() { return g_sim_us; }
void debug_write(const char *text) { std::fputs(text, stdout); }
}  // namespace ah::hal

namespace ah::sim {
void set_time_us(uint32_t t) { g_sim_us = t; }
void advance_us(uint32_t us) { g_sim_us += us; }
}  // namespace ah::sim
