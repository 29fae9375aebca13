// esc_output.h — the four ESC outputs: throttle u [%] -> pulse 1000 + 10 u us at
// 400 Hz, or OneShot125 (the same pulse divided by 8, at 2 kHz); docs/conventions.md.
//
// Motors are held at the minimum pulse whenever
//   - the vehicle is disarmed,
//   - the firmware came up from a watchdog reset, until clear_reset_lockout() (a
//     reset in flight must not spin the rotors up again by itself),
//   - no throttle command arrived for command_timeout_us.
// update(now) must run every main-loop pass; it re-evaluates those conditions.
//
// Pins: 4, 5, 6, 9 are all on FlexPWM2 (SM0, SM1, SM2 A, SM2 B; Teensyduino core teensy4/pwm.c), so
// the four outputs share one timer module and frequency, and none of them collides
// with Serial1/2 (0/1, 7/8), Wire (18/19), Wire1 (16/17) or SPI (10-13).
#pragma once

#include <cstdint>

#include "aerohook/ah_params.h"
#include "hal/pwm.h"

namespace ah::esc {

constexpr uint8_t kNumMotors = 4;

enum class Protocol : uint8_t { Pwm400, OneShot125 };
enum class ResetCause : uint8_t { PowerOn, Watchdog, Software, Unknown };
enum class ForcedMin : uint8_t { None, Disarmed, WatchdogReset, CommandTimeout, NotConfigured };
// ESC end-point calibration (props off, disarmed): the maximum pulse while the user
// connects the battery and the ESCs learn it (their beeps), then the minimum pulse,
// which they confirm, then normal output. The usual procedure for PWM ESCs
// (BLHeli / SimonK "throttle range calibration").
enum class CalPhase : uint8_t { Idle, High, Low };

struct EscConfig {
    Protocol protocol = Protocol::Pwm400;
    uint8_t pins[kNumMotors] = {4, 5, 6, 9};
    float pulse_min_us = 1000.0f;  // u = 0 %   (params.toml rotors.esc_pulse_min_us)
    float pulse_max_us = 2000.0f;  // u = 100 % (params.toml rotors.esc_pulse_max_us)
    uint32_t command_timeout_us = 100000;
};

// Takes the pulse end points from the vehicle parameters (params.toml).
void apply_vehicle(EscConfig &cfg, const ah_vehicle_t &vehicle);

class EscOutputs {
public:
    explicit EscOutputs(hal::Pwm &pwm) : pwm_(pwm) {}

    // Configures the channels and writes the minimum pulse. False if the PWM HAL
    // refuses a pin or frequency, or the pulse range is not increasing.
    bool begin(const EscConfig &cfg, ResetCause cause, uint32_t now_us);
    // Arming is refused (returns false) while the watchdog lockout holds.
    bool arm(bool armed, uint32_t now_us);
    void clear_reset_lockout() { lockout_ = false; }
    bool reset_lockout() const { return lockout_; }
    // Throttle per motor [%]; clamped to [0, 100], NaN -> 0.
    void set_throttle(const float u_percent[kNumMotors], uint32_t now_us);
    void update(uint32_t now_us);

    // Starts the calibration: high_us of maximum pulse, then low_us of minimum.
    // Refused while armed, during the watchdog lockout or when not configured.
    bool start_calibration(uint32_t now_us, uint32_t high_us, uint32_t low_us);
    void cancel_calibration(uint32_t now_us);
    CalPhase calibration_phase() const { return cal_phase_; }

    float frame_hz() const;
    float pulse_us(uint8_t motor) const { return pulse_us_[motor]; }
    float min_pulse_us() const;
    bool armed() const { return armed_; }
    ForcedMin forced_min() const { return forced_; }
    uint32_t rejected_commands() const { return rejected_; }

private:
    float pulse_for(float u_percent) const;

    hal::Pwm &pwm_;
    EscConfig cfg_;
    bool configured_ = false;
    bool armed_ = false;
    bool lockout_ = false;
    bool cmd_seen_ = false;
    uint32_t cmd_stamp_us_ = 0;
    float throttle_[kNumMotors] = {};
    float pulse_us_[kNumMotors] = {};
    ForcedMin forced_ = ForcedMin::NotConfigured;
    uint32_t rejected_ = 0;
    CalPhase cal_phase_ = CalPhase::Idle;
    uint32_t cal_start_us_ = 0, cal_high_us_ = 0, cal_low_us_ = 0;
};

}  // namespace ah::esc
