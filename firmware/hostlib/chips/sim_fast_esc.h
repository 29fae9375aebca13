/* sim_fast_esc.h — extern "C" surface of the C++ ESC input decoders (sim_fast_esc.cpp),
 * the ESCs' input stage (standard PWM / OneShot125 onto throttle, arming, noise rejection,
 * signal loss): the four ESCs read the firmware's PWM pins in one call per lockstep step.
 * host/aerohook/sim/devices/fast_esc.py reads this header itself
 * (aerohook.fwlib.header_cdef("sim_fast_esc.h")): keep it plain C (no macros, no inline
 * functions). ch: 0..3. */
#pragma once

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Configure ESC ch and put it at power-on; -1 for a bad channel or a configuration no
 * ESC takes (pulse range not increasing and positive, non-finite). */
int ah_fast_esc_config(int ch, double pulse_min_us, double pulse_max_us, int oneshot125, double arm_time_s,
                       double arm_below_pct, double signal_timeout_s, double accept_lo_us, double accept_hi_us);

/* One frame of ESC ch's input: high time [us] seen at t_s [s] ; -1 for a
 * bad channel. */
int ah_fast_esc_pulse(int ch, double width_us, double t_s);

/* The lockstep step: each ESC decodes the pulse on its PWM pin at t_s; throttle_out[4]
 * (may be NULL) gets the throttles [%] the motors are driven with (0 when not armed). */
void ah_fast_esc_step(double t_s, double *throttle_out);

/* State of ESC ch: throttle [%] (0 unless armed), armed, rejected pulses; NaN / -1
 * for a bad channel. */
double ah_fast_esc_throttle(int ch);
int ah_fast_esc_armed(int ch);
int64_t ah_fast_esc_rejected(int ch);

#ifdef __cplusplus
}
#endif
