// esc_output.cpp — ESC pulse outputs with the forced-minimum rules (see esc_output.h).
#include "esc/esc_output.h"

#include <cmath>
#include "hal/flashmem.h"

namespace ah::esc {
namespace {
constexpr float kOneShotDivider = 8.0f;  // OneShot125: 125-250 us for the same command
constexpr float kPwmHz = 400.0f;
constexpr float kOneShotHz = 2000.0f;    // 500 us frame > 250 us longest pulse
}  // namespace

void apply_vehicle(EscConfig &cfg, const ah_vehicle_t &vehicle)
{
    cfg.pulse_min_us = static_cast<float>(vehicle.esc_pulse_min_us);
    cfg.pulse_max_us = static_cast<float>(vehicle.esc_pulse_max_us);
}

float EscOutputs::frame_hz() const { return cfg_.protocol == Protocol::OneShot125 ? kOneShotHz : kPwmHz; }

float EscOutputs::min_pulse_us() const
{
    return cfg_.protocol == Protocol::OneShot125 ? cfg_.pulse_min_us / kOneShotDivider : cfg_.pulse_min_us;
}

float EscOutputs::pulse_for(float u) const
{
    // docs/conventions.md: pulse = 1000 + 10 u us for u in [0, 100] %, i.e. linear between the end points.
    const float p = cfg_.pulse_min_us + (cfg_.pulse_max_us - cfg_.pulse_min_us) * (u / 100.0f);
    return cfg_.protocol == Protocol::OneShot125 ? p / kOneShotDivider : p;
}

AH_FLASHMEM bool EscOutputs::begin(const EscConfig &cfg, ResetCause cause, uint32_t now_us)
{
    cfg_ = cfg;
    configured_ = false;
    armed_ = false;
    cmd_seen_ = false;
    lockout_ = (cause == ResetCause::Watchdog);
    for (uint8_t k = 0; k < kNumMotors; ++k) throttle_[k] = 0.0f;
    if (!(cfg.pulse_min_us > 0.0f && cfg.pulse_max_us > cfg.pulse_min_us)) {
        forced_ = ForcedMin::NotConfigured;
        return false;
    }
    for (uint8_t k = 0; k < kNumMotors; ++k)
        if (!pwm_.configure(k, cfg.pins[k], frame_hz())) {
            forced_ = ForcedMin::NotConfigured;
            return false;
        }
    configured_ = true;
    update(now_us);
    return true;
}

bool EscOutputs::arm(bool armed, uint32_t now_us)
{
    if (armed && (lockout_ || cal_phase_ != CalPhase::Idle)) {
        armed_ = false;
        update(now_us);
        return false;
    }
    armed_ = armed;
    update(now_us);
    return true;
}

void EscOutputs::set_throttle(const float u_percent[kNumMotors], uint32_t now_us)
{
    for (uint8_t k = 0; k < kNumMotors; ++k) {
        float u = u_percent[k];
        if (!std::isfinite(u)) {
            ++rejected_;
            u = 0.0f;
        }
        throttle_[k] = u < 0.0f ? 0.0f : (u > 100.0f ? 100.0f : u);
    }
    cmd_seen_ = true;
    cmd_stamp_us_ = now_us;
    update(now_us);
}

bool EscOutputs::start_calibration(uint32_t now_us, uint32_t high_us, uint32_t low_us)
{
    if (!configured_ || armed_ || lockout_ || high_us == 0 || low_us == 0) return false;
    cal_phase_ = CalPhase::High;
    cal_start_us_ = now_us;
    cal_high_us_ = high_us;
    cal_low_us_ = low_us;
    update(now_us);
    return true;
}

void EscOutputs::cancel_calibration(uint32_t now_us)
{
    cal_phase_ = CalPhase::Idle;
    update(now_us);
}

void EscOutputs::update(uint32_t now_us)
{
    if (!configured_) {
        forced_ = ForcedMin::NotConfigured;
        return;  // nothing to drive; the pins stay as the HAL left them (low)
    }
    if (cal_phase_ != CalPhase::Idle) {
        const uint32_t t = now_us - cal_start_us_;
        cal_phase_ = t < cal_high_us_ ? CalPhase::High : (t - cal_high_us_ < cal_low_us_ ? CalPhase::Low : CalPhase::Idle);
    }
    if (cal_phase_ != CalPhase::Idle) {
        forced_ = ForcedMin::Disarmed;  // not flying: the pulses are the calibration's
        const float p = cal_phase_ == CalPhase::High ? pulse_for(100.0f) : min_pulse_us();
        for (uint8_t k = 0; k < kNumMotors; ++k) {
            pulse_us_[k] = p;
            pwm_.set_pulse_us(k, p);
        }
        return;
    }
    if (lockout_) forced_ = ForcedMin::WatchdogReset;
    else if (!armed_) forced_ = ForcedMin::Disarmed;
    else if (!cmd_seen_ || static_cast<uint32_t>(now_us - cmd_stamp_us_) > cfg_.command_timeout_us)
        forced_ = ForcedMin::CommandTimeout;
    else forced_ = ForcedMin::None;
    for (uint8_t k = 0; k < kNumMotors; ++k) {
        pulse_us_[k] = forced_ == ForcedMin::None ? pulse_for(throttle_[k]) : min_pulse_us();
        pwm_.set_pulse_us(k, pulse_us_[k]);
    }
}

}  // namespace ah::esc
