// sim_fast_esc.cpp — C++ model of the ESCs' input stage: the four ESCs decode the pulses on
// the firmware's PWM pins in one call per lockstep step as a hobby ESC does (1000-2000 us or
// OneShot125 onto 0-100 % throttle, arming after a continuous low signal, noise pulses
// rejected, disarmed when the signal is lost). tests/firmware/hostlib/test_chip_esc_model.py
// checks the mapping. Host-only (firmware/hostlib): four decoders per simulation instance.
#include "sim_fast_esc.h"

#include <cmath>
#include <cstdint>

#include "../capi/app_api.h"  // ah_app_pwm_pulse_us: the quantised high time on an ESC pin
#include "../hal/sim_instance.h"

namespace {
using ah::sim::state;

constexpr int kEscs = 4;
constexpr double kOneshotDivider = 8.0;

struct EscDecoder {
    // configuration (fast_esc.EscConfig's fields)
    double pulse_min_us = 1000.0, pulse_max_us = 2000.0;
    bool oneshot125 = false;
    double arm_time_s = 0.5, arm_below_pct = 2.0, signal_timeout_s = 0.1;
    double accept_lo_us = 800.0, accept_hi_us = 2200.0;  // PWM units; / 8 for OneShot125
    // state
    bool armed = false;
    uint32_t rejected = 0;
    double throttle = 0.0;
    bool has_low_since = false, has_last_valid = false;
    double low_since = 0.0, last_valid = 0.0;

    void clear_state()
    {
        armed = false;
        rejected = 0;
        throttle = 0.0;
        has_low_since = has_last_valid = false;
        low_since = last_valid = 0.0;
    }
    void check_signal(double t_s)
    {
        if (!has_last_valid || t_s - last_valid > signal_timeout_s) {
            armed = false;
            has_low_since = false;
            throttle = 0.0;
        }
    }
    void pulse(double width_us, double t_s)
    {
        const double scale = oneshot125 ? kOneshotDivider : 1.0;
        if (!(std::isfinite(width_us) && accept_lo_us / scale <= width_us && width_us <= accept_hi_us / scale)) {
            ++rejected;
            check_signal(t_s);
            return;
        }
        const double w = width_us * scale;
        double u = (w - pulse_min_us) / (pulse_max_us - pulse_min_us) * 100.0;
        u = u > 100.0 ? 100.0 : u < 0.0 ? 0.0 : u;
        has_last_valid = true;
        last_valid = t_s;
        if (!armed) {
            if (u < arm_below_pct) {
                if (!has_low_since) {
                    has_low_since = true;
                    low_since = t_s;
                }
                if (t_s - low_since >= arm_time_s) armed = true;
            } else {
                has_low_since = false;
            }
        }
        throttle = u;
    }
    double output() const { return armed ? throttle : 0.0; }
};

// what the chips of one simulated board hold (sim_instance.h)
struct EscState {
    EscDecoder esc[kEscs];
};
EscState &escs() { return state<EscState>(); }

}  // namespace

extern "C" {

// Configure ESC ch (0..3) and put it at power-on; -1 for a bad channel or a configuration
// no ESC takes (pulse range not increasing and positive, non-finite).
int ah_fast_esc_config(int ch, double pulse_min_us, double pulse_max_us, int oneshot125, double arm_time_s,
                       double arm_below_pct, double signal_timeout_s, double accept_lo_us, double accept_hi_us)
{
    if (ch < 0 || ch >= kEscs) return -1;
    const double v[8] = {pulse_min_us, pulse_max_us, arm_time_s, arm_below_pct, signal_timeout_s, accept_lo_us,
                         accept_hi_us, 0.0};
    for (double x : v)
        if (!std::isfinite(x)) return -1;
    if (!(pulse_max_us > pulse_min_us && pulse_min_us > 0.0)) return -1;
    EscDecoder &e = escs().esc[ch];
    e.pulse_min_us = pulse_min_us;
    e.pulse_max_us = pulse_max_us;
    e.oneshot125 = oneshot125 != 0;
    e.arm_time_s = arm_time_s;
    e.arm_below_pct = arm_below_pct;
    e.signal_timeout_s = signal_timeout_s;
    e.accept_lo_us = accept_lo_us;
    e.accept_hi_us = accept_hi_us;
    e.clear_state();
    return 0;
}

// One frame of ESC ch's input: high time [us] seen at t_s [s].
int ah_fast_esc_pulse(int ch, double width_us, double t_s)
{
    if (ch < 0 || ch >= kEscs) return -1;
    escs().esc[ch].pulse(width_us, t_s);
    return 0;
}

// The lockstep step: each ESC decodes the pulse on its PWM pin at t_s; throttle_out[4]
// gets the throttles [%] the motors are driven with (0 when not armed).
void ah_fast_esc_step(double t_s, double *throttle_out)
{
    for (int k = 0; k < kEscs; ++k) {
        escs().esc[k].pulse(static_cast<double>(ah_app_pwm_pulse_us(k)), t_s);
        if (throttle_out) throttle_out[k] = escs().esc[k].output();
    }
}

// State of ESC ch: throttle [%] (0 unless armed), armed, rejected pulses; -1 / NaN for a bad channel.
double ah_fast_esc_throttle(int ch) { return ch >= 0 && ch < kEscs ? escs().esc[ch].output() : NAN; }
int ah_fast_esc_armed(int ch) { return ch >= 0 && ch < kEscs ? (escs().esc[ch].armed ? 1 : 0) : -1; }
int64_t ah_fast_esc_rejected(int ch) { return ch >= 0 && ch < kEscs ? int64_t(escs().esc[ch].rejected) : -1; }

}  // extern "C"
