/* sim_fast_xh430.h — extern "C" surface of the C++ XH430-W210 servo chain (sim_fast_xh430.cpp):
 * the control table, Protocol 2.0 instructions and status packets of the ROBOTIS e-manual.
 * host/aerohook/sim/devices/fast_xh430.py reads this header itself (aerohook.fwlib.header_cdef):
 * keep it plain C (no macros, no inline functions). */
#pragma once

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum {
    AH_FAST_DXL_TABLE_SIZE = 662,   // control table bytes, through the second indirect data block
    AH_FAST_DXL_MAX_SERVOS = 4,
    AH_FAST_DXL_MAX_INPUT = 8192,   // bytes per transmit (the sim UART's wire holds 1024)
    AH_FAST_DXL_COUNT_INSTRUCTIONS = 0,
    AH_FAST_DXL_COUNT_CRC_ERRORS = 1
};

/* error returns (all but EOVERFLOW leave the chain as it was) */
enum {
    AH_FAST_DXL_EARG = -1,      // bad servo index, non-finite or unrepresentable value, bad size
    AH_FAST_DXL_ETOOLONG = -2,  // more than AH_FAST_DXL_MAX_INPUT bytes in one transmit
    AH_FAST_DXL_ENOBAUD = -3,   // exchange: the firmware's dxl UART has no baud rate (not begun)
    AH_FAST_DXL_EOVERFLOW = -4  // reply store full (beyond the bounds of AH_FAST_DXL_MAX_INPUT; not reached)
};

// Power-on of n (1..4) servos, like XH430(ids[k], zero_counts=..., k_m=..., iota=...,
// voltage=..., temperature=...); replaces the whole chain.
int ah_fast_dxl_reset(int n, const uint8_t ids[], const int32_t zero_counts[], const double k_m[],
                      const double iota[], double voltage, double temperature);
int ah_fast_dxl_count(void);
// XH430.set_joint(theta, theta_dot, time_s=time_s) / without time_s (Realtime Tick kept).
int ah_fast_dxl_set_joint(int k, double theta, double theta_dot, double time_s);
int ah_fast_dxl_set_joint_untimed(int k, double theta, double theta_dot);
// XH430.voltage / .temperature (read by the next set_joint).
int ah_fast_dxl_set_supply(int k, double voltage, double temperature);
// An ideal bus (every servo listens, IDs unique): instruction bytes in; returns the number of status packets, each then
// read with ah_fast_dxl_reply (bytes, start delay [us]; valid until the next transmit).
int ah_fast_dxl_transmit(const uint8_t *data, size_t n, double byte_time_us);
int ah_fast_dxl_reply(int i, uint8_t *out, size_t cap, double *start_us);
// The same on a real line at baud (8N1, 10 bits a byte): only the servos whose Baud Rate
// matches within 3 % hear it; overlapping replies are merged byte slot by byte slot.
int ah_fast_dxl_transmit_line(const uint8_t *data, size_t n, double baud);
// The SITL step (Sitl._exchange_dxl): the firmware's dxl wire bytes -> set_joint of every
// servo (theta[k], theta_dot[k], time_s) -> transmit -> every reply pushed back at
// now + int(start). Returns the reply bytes the UART accepted, 0 without wire bytes.
int ah_fast_dxl_exchange(const double theta[], const double theta_dot[], double time_s);
// The same for a chain of two, in scalars (cffi's cheapest crossing).
int ah_fast_dxl_exchange2(double theta0, double theta1, double theta_dot0, double theta_dot1, double time_s);
// For the tests: when the last exchange pushed reply i to start (0 outside it), and the
// wire bytes it took (up to cap; returns how many were copied).
uint32_t ah_fast_dxl_reply_at(int i);
size_t ah_fast_dxl_last_wire(uint8_t *out, size_t cap);
// XH430.current_command() [A] and torque() [N m]; NaN for a bad index.
double ah_fast_dxl_current(int k);
double ah_fast_dxl_torque(int k);
// The control table: copies AH_FAST_DXL_TABLE_SIZE bytes; poke writes raw bytes (table[a:a+n] = data).
int ah_fast_dxl_table(int k, uint8_t *out);
int ah_fast_dxl_poke(int k, size_t addr, const uint8_t *data, size_t n);
int ah_fast_dxl_inject_hardware_error(int k, int64_t bits);
int64_t ah_fast_dxl_counter(int k, int which);

#ifdef __cplusplus
}
#endif
