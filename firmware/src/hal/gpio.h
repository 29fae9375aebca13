// gpio.h — digital pins (Teensy pin numbers). Implemented by hal/teensy/ and the
// host sim HAL (which keeps the pin levels in memory for tests).
#pragma once

#include <cstdint>

namespace ah::hal {

enum class PinMode : uint8_t { input = 0, input_pullup = 1, output = 2, output_open_drain = 3 };

void gpio_mode(uint8_t pin, PinMode mode);
void gpio_write(uint8_t pin, bool high);
bool gpio_read(uint8_t pin);

}  // namespace ah::hal
