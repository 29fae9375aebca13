// teensy_pwm.cpp — PWM outputs on the Teensy 4 FlexPWM/QuadTimer pins (Teensy only).
//
// analogWriteFrequency() rewrites a whole FlexPWM submodule, so channels that share a
// submodule must share the frame rate; the ESC pins (4, 5, 6, 9) are all on FlexPWM2
// at the same rate (esc/esc_output.h). analogWriteResolution() is global: this HAL
// owns it and sets kPwmResolutionBits once.
#include <Arduino.h>

#include "hal/pwm_duty.h"
#include "hal/teensy/teensy_pwm.h"

namespace ah::hal {
namespace {

constexpr uint8_t kMaxChannels = 8;

bool pwm_capable(uint8_t pin)
{
    // Teensy 4.0: 0-15, 18, 19, 22-25, 28, 29, 33-39 (Teensyduino core teensy4/pwm.c, PJRC td_pulse)
    return pin <= 15 || pin == 18 || pin == 19 || (pin >= 22 && pin <= 25) || pin == 28 || pin == 29 ||
           (pin >= 33 && pin <= 39);
}

class TeensyPwm final : public Pwm {
public:
    bool configure(uint8_t channel, uint8_t pin, float frequency_hz) override
    {
        if (channel >= kMaxChannels || !pwm_capable(pin) || !(frequency_hz > 0.0f) || frequency_hz > 100000.0f)
            return false;
        analogWriteResolution(kPwmResolutionBits);
        analogWriteFrequency(pin, frequency_hz);
        analogWrite(pin, 0);
        pin_[channel] = pin;
        hz_[channel] = frequency_hz;
        used_[channel] = true;
        return true;
    }
    void set_pulse_us(uint8_t channel, float pulse_us) override
    {
        if (channel >= kMaxChannels || !used_[channel]) return;
        analogWrite(pin_[channel], static_cast<int>(pwm_duty_counts(pulse_us, hz_[channel], kPwmResolutionBits)));
    }
    float frequency_hz(uint8_t channel) const override { return channel < kMaxChannels ? hz_[channel] : 0.0f; }

private:
    uint8_t pin_[kMaxChannels] = {};
    float hz_[kMaxChannels] = {};
    bool used_[kMaxChannels] = {};
};

TeensyPwm g_pwm;

}  // namespace

Pwm &teensy_pwm() { return g_pwm; }

}  // namespace ah::hal
