/* esc_api.h — extern "C" surface of the ESC outputs (esc_api.cpp) on a SimPwm in the
 * firmware host library (libah_fw.so); the context lives in caller memory (ahesc_size()).
 * host/aerohook/fw_esc.py reads this header itself (aerohook.fwlib.header_cdef): keep
 * it plain C (no macros, no inline functions). */
#pragma once

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

size_t ahesc_size(void);
/* The pulse end points compiled into the firmware (generated from params.toml) [us]. */
void ahesc_vehicle_pulse_range(float out[2]);
/* protocol 0 = PWM 400 Hz, 1 = OneShot125; reset_cause 0 power-on, 1 watchdog,
 * 2 software, 3 unknown. Returns 1 when every channel was configured. */
int ahesc_init(void *mem, int protocol, const uint8_t pins[4], float pulse_min_us, float pulse_max_us,
               uint32_t command_timeout_us, int reset_cause, uint32_t now);
int ahesc_arm(void *mem, int armed, uint32_t now);
void ahesc_clear_reset_lockout(void *mem);
void ahesc_set_throttle(void *mem, const float u[4], uint32_t now);
void ahesc_update(void *mem, uint32_t now);
/* What is on the pin: quantised high time [us], frame rate [Hz], pin number, duty. */
float ahesc_pin_pulse_us(const void *mem, uint8_t k);
float ahesc_pin_frequency_hz(const void *mem, uint8_t k);
int ahesc_pin(const void *mem, uint8_t k);
uint32_t ahesc_pin_duty(const void *mem, uint8_t k);
/* The pulse the ESC module commanded (before quantisation) [us]. */
float ahesc_commanded_pulse_us(const void *mem, uint8_t k);
/* 0 none, 1 disarmed, 2 watchdog reset, 3 command timeout, 4 not configured */
int ahesc_forced_min(const void *mem);
int ahesc_armed(const void *mem);
uint32_t ahesc_rejected(const void *mem);
/* End-point calibration: 1 when started; phase 0 idle, 1 high (maximum pulse), 2 low. */
int ahesc_start_calibration(void *mem, uint32_t now, uint32_t high_us, uint32_t low_us);
int ahesc_calibration_phase(const void *mem);

#ifdef __cplusplus
}
#endif
