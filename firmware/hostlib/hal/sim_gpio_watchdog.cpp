// sim_gpio_watchdog.cpp — host GPIO (levels kept in memory) and a watchdog model
// that only records what the firmware asked for (tests read it back).
#include "hal/gpio.h"
#include "hal/hal.h"
#include "hal/watchdog.h"
#include "sim_hal.h"
#include "sim_instance.h"

namespace {
constexpr uint8_t kPins = 64;
// the pins and the watchdog of one simulated board (sim_instance.h)
struct GpioState {
    bool level[kPins] = {};
    ah::hal::PinMode mode[kPins] = {};
    bool wd_running = false;
    uint32_t wd_timeout_ms = 0;
    uint32_t wd_kick_us = 0;
    bool wd_bitten = false;
};
GpioState &io() { return ah::sim::state<GpioState>(); }
}  // namespace

namespace ah::hal {
void gpio_mode(uint8_t pin, PinMode mode)
{
    if (pin >= kPins) return;
    io().mode[pin] = mode;
    if (mode == PinMode::input_pullup) io().level[pin] = true;
}
void gpio_write(uint8_t pin, bool high)
{
    if (pin < kPins) io().level[pin] = high;
}
bool gpio_read(uint8_t pin) { return pin < kPins ? io().level[pin] : false; }

void watchdog_start(uint32_t timeout_ms)
{
    io().wd_running = true;
    io().wd_timeout_ms = timeout_ms;
    io().wd_kick_us = micros();
}
void watchdog_kick() { io().wd_kick_us = micros(); }
bool watchdog_caused_reset() { return io().wd_bitten; }
}  // namespace ah::hal

namespace ah::sim {
bool watchdog_running() { return io().wd_running; }
uint32_t watchdog_timeout_ms() { return io().wd_timeout_ms; }
uint32_t watchdog_last_kick_us() { return io().wd_kick_us; }
void set_watchdog_reset_cause(bool bitten) { io().wd_bitten = bitten; }
}  // namespace ah::sim
