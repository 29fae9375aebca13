// sim_gpio_watchdog.cpp — host GPIO (levels kept in memory) and a watchdog model
// that only records what the firmware asked for (tests read it back).
#include "hal/gpio.h"
#include "hal/hal.h"
#include "hal/watchdog.h"
#include "sim_hal.h"

namespace {
constexpr uint8_t kPins = 64;
bool g_level[kPins];
ah::hal::PinMode g_mode[kPins];
bool g_wd_running = false;
uint32_t g_wd_timeout_ms = 0;
uint32_t g_wd_kick_us = 0;
bool g_wd_bitten = false;
}  // namespace

namespace ah::hal {
void gpio_mode(uint8_t pin, PinMode mode)
{
    if (pin >= kPins) return;
    g_mode[pin] = mode;
    if (mode == PinMode::input_pullup) g_level[pin] = true;
}
void gpio_write(uint8_t pin, bool high)
{
    if (pin < kPins) g_level[pin] = high;
}
bool gpio_read(uint8_t pin) { return pin < kPins ? g_level[pin] : false; }

void watchdog_start(uint32_t timeout_ms)
{
    g_wd_running = true;
    g_wd_timeout_ms = timeout_ms;
    g_wd_kick_us = micros();
}
void watchdog_kick() { g_wd_kick_us = micros(); }
bool watchdog_caused_reset() { return g_wd_bitten; }
}  // namespace ah::hal

namespace ah::sim {
bool watchdog_running() { return g_wd_running; }
uint32_t watchdog_timeout_ms() { return g_wd_timeout_ms; }
uint32_t watchdog_last_kick_us() { return g_wd_kick_us; }
void set_watchdog_reset_cause(bool bitten) { g_wd_bitten = bitten; }
}  // namespace ah::sim
