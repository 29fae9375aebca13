// watchdog.h — hardware watchdog: once started it resets the MCU unless kicked
// within the timeout. The ESC layer forces motors to minimum at start-up when
// watchdog_caused_reset() says the last reset was a watchdog bite.
#pragma once

#include <cstdint>

namespace ah::hal {

// Start the watchdog (cannot be stopped again on the Teensy). timeout_ms is rounded
// up to the hardware's resolution (0.5 s steps for the i.MX RT WDOG1, 0.5..128 s).
void watchdog_start(uint32_t timeout_ms);
void watchdog_kick();
// true when the previous reset was caused by the watchdog.
bool watchdog_caused_reset();

}  // namespace ah::hal
