// esc_api.cpp — extern "C" surface of the ESC outputs for Python
// (host/aerohook/fw_esc.py) on a SimPwm; the context lives in caller memory.
#include "esc_api.h"

#include <cstddef>
#include <new>

#include "app/vehicle_default.h"
#include "esc/esc_output.h"
#include "../hal/sim_pwm.h"

using namespace ah;

namespace {
struct EscCtx {
    hostlib::SimPwm pwm;
    esc::EscOutputs esc{pwm};
};
EscCtx *ctx(void *p) { return static_cast<EscCtx *>(p); }
const EscCtx *cctx(const void *p) { return static_cast<const EscCtx *>(p); }
}  // namespace

extern "C" {

size_t ahesc_size(void) { return sizeof(EscCtx); }
// The pulse end points compiled into the firmware (generated from params.toml) [us].
void ahesc_vehicle_pulse_range(float out[2])
{
    const esc::EscConfig cfg = config_from_default_vehicle<esc::EscConfig>();
    out[0] = cfg.pulse_min_us;
    out[1] = cfg.pulse_max_us;
}
// protocol 0 = PWM 400 Hz, 1 = OneShot125; reset_cause 0 power-on, 1 watchdog,
// 2 software, 3 unknown. Returns 1 when every channel was configured.
int ahesc_init(void *mem, int protocol, const uint8_t pins[4], float pulse_min_us, float pulse_max_us,
               uint32_t command_timeout_us, int reset_cause, uint32_t now)
{
    auto *c = new (mem) EscCtx();
    esc::EscConfig cfg;
    cfg.protocol = protocol == 1 ? esc::Protocol::OneShot125 : esc::Protocol::Pwm400;
    for (int k = 0; k < 4; ++k) cfg.pins[k] = pins[k];
    cfg.pulse_min_us = pulse_min_us;
    cfg.pulse_max_us = pulse_max_us;
    cfg.command_timeout_us = command_timeout_us;
    const esc::ResetCause cause = reset_cause == 1   ? esc::ResetCause::Watchdog
                                  : reset_cause == 2 ? esc::ResetCause::Software
                                  : reset_cause == 3 ? esc::ResetCause::Unknown
                                                     : esc::ResetCause::PowerOn;
    return c->esc.begin(cfg, cause, now) ? 1 : 0;
}
int ahesc_arm(void *mem, int armed, uint32_t now) { return ctx(mem)->esc.arm(armed != 0, now) ? 1 : 0; }
void ahesc_clear_reset_lockout(void *mem) { ctx(mem)->esc.clear_reset_lockout(); }
void ahesc_set_throttle(void *mem, const float u[4], uint32_t now) { ctx(mem)->esc.set_throttle(u, now); }
void ahesc_update(void *mem, uint32_t now) { ctx(mem)->esc.update(now); }
// What is on the pin: quantised high time [us], frame rate [Hz], pin number.
float ahesc_pin_pulse_us(const void *mem, uint8_t k) { return cctx(mem)->pwm.pulse_us(k); }
float ahesc_pin_frequency_hz(const void *mem, uint8_t k) { return cctx(mem)->pwm.frequency_hz(k); }
int ahesc_pin(const void *mem, uint8_t k) { return cctx(mem)->pwm.pin(k); }
uint32_t ahesc_pin_duty(const void *mem, uint8_t k) { return cctx(mem)->pwm.duty(k); }
// The pulse the ESC module commanded (before quantisation).
float ahesc_commanded_pulse_us(const void *mem, uint8_t k) { return cctx(mem)->esc.pulse_us(k); }
// 0 none, 1 disarmed, 2 watchdog reset, 3 command timeout, 4 not configured
int ahesc_forced_min(const void *mem) { return static_cast<int>(cctx(mem)->esc.forced_min()); }
int ahesc_armed(const void *mem) { return cctx(mem)->esc.armed() ? 1 : 0; }
uint32_t ahesc_rejected(const void *mem) { return cctx(mem)->esc.rejected_commands(); }
int ahesc_start_calibration(void *mem, uint32_t now, uint32_t high_us, uint32_t low_us)
{
    return ctx(mem)->esc.start_calibration(now, high_us, low_us) ? 1 : 0;
}
int ahesc_calibration_phase(const void *mem) { return static_cast<int>(cctx(mem)->esc.calibration_phase()); }

}  // extern "C"
