// sim_pwm.h — host implementation of hal::Pwm: records, per channel, the pin, frame
// rate and the pulse the Teensy timer would produce (the same duty quantisation as
// hal/teensy/teensy_pwm.cpp), for the ESC simulator to decode.
#pragma once

#include <cstdint>

#include "hal/pwm.h"

namespace ah::hostlib {

class SimPwm final : public hal::Pwm {
public:
    static constexpr uint8_t kChannels = 8;
    bool configure(uint8_t channel, uint8_t pin, float frequency_hz) override;
    void set_pulse_us(uint8_t channel, float pulse_us) override;
    float frequency_hz(uint8_t channel) const override { return channel < kChannels ? hz_[channel] : 0.0f; }

    uint8_t pin(uint8_t channel) const { return channel < kChannels ? pin_[channel] : 0; }
    uint32_t duty(uint8_t channel) const { return channel < kChannels ? duty_[channel] : 0; }
    // High time on the pin [us] after quantisation.
    float pulse_us(uint8_t channel) const;

private:
    uint8_t pin_[kChannels] = {};
    float hz_[kChannels] = {};
    uint32_t duty_[kChannels] = {};
    bool used_[kChannels] = {};
};

}  // namespace ah::hostlib
