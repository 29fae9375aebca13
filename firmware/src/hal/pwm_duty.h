// pwm_duty.h — pulse width -> analogWrite() value for the Teensy 4 timers, shared by
// the Teensy HAL and the host PWM model so both quantise the same way
// (Teensyduino core teensy4/pwm.c: duty = pulse_us * f_Hz * 2^bits / 1e6, 2^bits = always high).
#pragma once

#include <cstdint>

namespace ah::hal {

constexpr uint8_t kPwmResolutionBits = 15;  // 2.5 ms / 32768 = 76 ns per count at 400 Hz

inline uint32_t pwm_duty_counts(float pulse_us, float frequency_hz, uint8_t bits)
{
    const float full = static_cast<float>(1u << bits);
    if (!(pulse_us > 0.0f) || !(frequency_hz > 0.0f)) return 0;  // also NaN
    float d = pulse_us * frequency_hz * 1e-6f * full + 0.5f;
    if (d > full) d = full;
    return static_cast<uint32_t>(d);
}

// The pulse a duty value produces [us] (ignoring the timer's own tick rounding).
inline float pwm_pulse_from_counts(uint32_t counts, float frequency_hz, uint8_t bits)
{
    return static_cast<float>(counts) / static_cast<float>(1u << bits) / frequency_hz * 1e6f;
}

}  // namespace ah::hal
