// sim_hal.h — host-only controls of the sim HAL (clock, I2C fault injection),
// used by the extern "C" surface in sensors_api.cpp. Not part of firmware/src.
#pragma once

#include <cstdint>

#include "hal/i2c.h"

namespace ah::sim {

// The simulated clock behind hal::micros().
void set_time_us(uint32_t t);
void advance_us(uint32_t us);

// Device-simulator callback: one I2C transfer on `port` to `addr`; returns an
// I2cCallbackResult. rx must be filled with nrx bytes when it returns cb_ok.
enum I2cCallbackResult : int { cb_ok = 0, cb_nak_addr = 1, cb_nak_data = 2 };
using I2cCallback = int (*)(uint8_t port, uint8_t addr, uint32_t now_us, const uint8_t *tx, uint16_t ntx,
                            uint8_t *rx, uint16_t nrx);
void set_i2c_callback(I2cCallback cb);

// C++ models of the IMUs and magnetometers (sim_fast_chips.cpp) answer Wire before the
// callback: the result of a transfer they own (cb_ok / cb_nak_data), or fast_not_mine.
// set_i2c_callback() turns them off (ah_fast_chips_enable() turns them on).
enum : int { fast_not_mine = -1 };
int fast_chip_transfer(uint8_t port, uint8_t addr, uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx,
                       uint16_t nrx);
void fast_chips_off();
// The barometers (sim_fast_baro.cpp), asked by fast_chip_transfer for the addresses the
// IMUs and magnetometers do not own; fast_chips_off() turns them off too.
int fast_baro_transfer(uint8_t port, uint8_t addr, uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx,
                       uint16_t nrx);
void fast_baros_off();

// Faults injected between the master and the simulators.
enum I2cFault : int {
    fault_none = 0,
    fault_nak = 1,          // the device ACKs its address but NAKs data (busy / broken)
    fault_vanish = 2,       // the device is gone: its address is not acknowledged
    fault_timeout = 3,      // the device stretches SCL forever: every transfer runs into its timeout
    fault_stuck_sda = 4,    // a slave holds SDA low; recover() (9 clocks + STOP) releases it
    fault_stuck_sda_hard = 5,  // SDA shorted low: recover() cannot help
};
// Per device (addr) for nak/vanish/timeout; per port (addr ignored) for stuck SDA.
void set_i2c_fault(uint8_t port, uint8_t addr, int fault);
void clear_i2c_faults();
// A new vehicle on the same buses: statistics and outcome counters from zero.
void reset_i2c_counters();

struct I2cStats {
    uint32_t transfers;
    uint32_t failures;
    uint32_t recoveries;
    uint32_t busy_us;  // sim time spent in transfers and recoveries
};
I2cStats i2c_stats(uint8_t port);

// For the lockstep bench: while on, the wall time the device models spend answering
// transfers (fast chips or callback) is added up, per instance [ns].
void set_device_timing(bool on);
double take_device_time_ns();

// Watchdog and GPIO state for tests.
bool watchdog_running();
uint32_t watchdog_timeout_ms();
uint32_t watchdog_last_kick_us();
// what watchdog_caused_reset() reports (a test boots the firmware "after a bite")
void set_watchdog_reset_cause(bool bitten);

}  // namespace ah::sim
