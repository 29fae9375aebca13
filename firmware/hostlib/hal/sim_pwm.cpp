// sim_pwm.cpp — recorded PWM outputs (see sim_pwm.h).
#include "sim_pwm.h"

#include "hal/pwm_duty.h"

namespace ah::hostlib {
namespace {
bool pwm_capable(uint8_t pin)
{
    // Teensy 4.0 PWM pins (the PJRC pinout card); the host refuses what the board refuses.
    return pin <= 15 || pin == 18 || pin == 19 || (pin >= 22 && pin <= 25) || pin == 28 || pin == 29 ||
           (pin >= 33 && pin <= 39);
}
}  // namespace

bool SimPwm::configure(uint8_t channel, uint8_t pin, float frequency_hz)
{
    if (channel >= kChannels || !pwm_capable(pin) || !(frequency_hz > 0.0f) || frequency_hz > 100000.0f) return false;
    pin_[channel] = pin;
    hz_[channel] = frequency_hz;
    duty_[channel] = 0;
    used_[channel] = true;
    return true;
}

void SimPwm::set_pulse_us(uint8_t channel, float pulse_us)
{
    if (channel >= kChannels || !used_[channel]) return;
    duty_[channel] = hal::pwm_duty_counts(pulse_us, hz_[channel], hal::kPwmResolutionBits);
}

float SimPwm::pulse_us(uint8_t channel) const
{
    if (channel >= kChannels || !used_[channel]) return 0.0f;
    return hal::pwm_pulse_from_counts(duty_[channel], hz_[channel], hal::kPwmResolutionBits);
}

}  // namespace ah::hostlib
