// pwm.h — pulse outputs (ESCs, servos): a channel is a pin on a timer; callers set
// the frame rate and the high time in microseconds, the HAL turns that into timer
// counts. Implementations: hal/teensy/teensy_pwm.* (analogWriteFrequency /
// analogWriteResolution / analogWrite) and firmware/hostlib/sim_pwm.* (records
// the pulses for the ESC simulator).
#pragma once

#include <cstdint>

namespace ah::hal {

class Pwm {
public:
    // Binds a channel to a pin and sets its frame rate; returns false for a pin that
    // cannot make PWM or a frequency the timer cannot make.
    virtual bool configure(uint8_t channel, uint8_t pin, float frequency_hz) = 0;
    // High time of each frame [us]; clamped by the implementation to [0, period].
    virtual void set_pulse_us(uint8_t channel, float pulse_us) = 0;
    virtual float frequency_hz(uint8_t channel) const = 0;

protected:
    ~Pwm() = default;  // never deleted through the interface (no heap)
};

}  // namespace ah::hal
