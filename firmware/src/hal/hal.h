// hal.h — the hardware abstraction every firmware module above it uses.
//
// Two implementations: hal/teensy/ (Teensyduino, the only code that includes
// Arduino headers) and the host/sim one linked into SITL and the host tests.
// Everything above this interface builds and runs on the host too.
#pragma once

#include <cstdint>

namespace ah::hal {

// Monotonic microseconds since start-up (wraps after ~71 minutes on 32 bits, so
// callers compare with unsigned subtraction).
uint32_t micros();

// Debug text on the console (USB serial on the Teensy, stdout in SITL).
void debug_write(const char *text);

}  // namespace ah::hal
