// teensy_main.cpp — Arduino entry points and the Teensy HAL (Teensyduino only).
// Built by PlatformIO's [env:teensy40]; excluded from `make target` and SITL.
#include <Arduino.h>

#include "app/app.h"
#include "hal/hal.h"

namespace ah::hal {
uint32_t micros() { return ::micros(); }
void debug_write(const char *text) { Serial.print(text); }
}  // namespace ah::hal

static uint32_t g_last_us;

void setup()
{
    Serial.begin(115200);
    ah::app::setup();
    g_last_us = ::micros();
}

void loop()
{
    const uint32_t now = ::micros();
    if (now - g_last_us < 1000u) return;  // 1 kHz
    g_last_us += 1000u;
    const double omega[3] = {0.0, 0.0, 0.0};
    ah::app::step(omega, 1e-3);
}
