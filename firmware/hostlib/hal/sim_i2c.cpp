// sim_i2c.cpp — the host I2C HAL: transfers go to a device-simulator callback
// (Python, through cffi) unless a C++ chip model owns the address and cost sim time like the real bus: 9 clocks per byte
// plus START/STOP at the configured clock; a fault costs the full timeout.
#include <chrono>
#include <cstring>

#include "hal/hal.h"
#include "hal/i2c.h"
#include "sim_hal.h"
#include "sim_instance.h"

namespace ah::sim {
namespace {

constexpr uint32_t kRecoverClocks = 10;  // 9 clocks + STOP

I2cCallback device_callback();  // the selected instance's (below)
double *device_timer();          // nullptr unless set_device_timing(true)

class SimI2cBus final : public hal::I2cBus {
public:
    uint8_t port = 0;
    uint32_t clock_hz = 400000;
    int faults[128] = {};
    int port_fault = fault_none;
    I2cStats stats = {};
    void reset_counts()
    {
        stats = I2cStats{};
        counters_ = hal::I2cCounters{};
    }

    hal::I2cStatus transfer(uint8_t addr7, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx,
                            uint32_t timeout_us) override
    {
        return tally(transfer_once(addr7, tx, ntx, rx, nrx, timeout_us));
    }

    hal::I2cStatus transfer_once(uint8_t addr7, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx,
                                 uint32_t timeout_us)
    {
        if (addr7 > 0x7F || ntx > kMaxTransfer || nrx > kMaxTransfer || (ntx && !tx) || (nrx && !rx))
            return hal::I2cStatus::bad_arg;
        if (nrx) std::memset(rx, 0xFF, nrx);  // an undriven bus reads high
        ++stats.transfers;
        if (port_fault == fault_stuck_sda || port_fault == fault_stuck_sda_hard) {
            // the master waits for the bus to become idle until its timeout
            spend(timeout_us);
            return fail(hal::I2cStatus::bus_stuck);
        }
        const int f = faults[addr7];
        if (f == fault_timeout) {
            spend(timeout_us);
            return fail(hal::I2cStatus::timeout);
        }
        // START + address byte, then data bytes; a read adds a repeated START + address
        uint32_t bits = 1 + 9 + 9u * ntx + 1;
        if (nrx) bits += (ntx ? 1 + 9 : 0) + 9u * nrx;
        if (f == fault_vanish) {
            spend(bits_us(1 + 9 + 1));
            return fail(hal::I2cStatus::nak);
        }
        if (f == fault_nak) {
            spend(bits_us(1 + 9 + 9 + 1));
            return fail(hal::I2cStatus::nak);
        }
        double *const timer = device_timer();
        const auto t0 = timer ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
        int r = fast_chip_transfer(port, addr7, hal::micros(), tx, ntx, rx, nrx);
        if (r == fast_not_mine) {
            const I2cCallback cb = device_callback();
            r = cb ? cb(port, addr7, hal::micros(), tx, ntx, rx, nrx) : int(cb_nak_addr);
        }
        if (timer) *timer += std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
        if (r == cb_nak_addr) {
            spend(bits_us(1 + 9 + 1));
            if (nrx) std::memset(rx, 0xFF, nrx);
            return fail(hal::I2cStatus::nak);
        }
        if (r != cb_ok) {
            spend(bits_us(bits));
            if (nrx) std::memset(rx, 0xFF, nrx);
            return fail(hal::I2cStatus::nak);
        }
        const uint32_t us = bits_us(bits);
        if (us > timeout_us) {  // the transfer itself is longer than allowed
            spend(timeout_us);
            return fail(hal::I2cStatus::timeout);
        }
        spend(us);
        return hal::I2cStatus::ok;
    }

    hal::I2cStatus recover() override
    {
        ++stats.recoveries;
        spend(bits_us(kRecoverClocks));
        if (port_fault == fault_stuck_sda) port_fault = fault_none;  // the slave finished its byte
        return port_fault == fault_stuck_sda_hard ? hal::I2cStatus::bus_stuck : hal::I2cStatus::ok;
    }

    void set_clock(uint32_t hz) override { clock_hz = hz ? hz : 100000; }

private:
    uint32_t bits_us(uint32_t bits) const { return static_cast<uint32_t>((bits * 1000000ull + clock_hz - 1) / clock_hz); }
    void spend(uint32_t us)
    {
        stats.busy_us += us;
        advance_us(us);
    }
    hal::I2cStatus fail(hal::I2cStatus s)
    {
        ++stats.failures;
        return s;
    }
};

// the buses of one simulated board (sim_instance.h)
struct I2cState {
    SimI2cBus buses[hal::kI2cPortCount];
    I2cCallback cb = nullptr;
    bool timing = false;
    double device_ns = 0.0;
};
I2cState &i2c() { return state<I2cState>(); }
I2cCallback device_callback() { return i2c().cb; }
double *device_timer() { return i2c().timing ? &i2c().device_ns : nullptr; }

SimI2cBus &bus(uint8_t port)
{
    const uint8_t p = port < hal::kI2cPortCount ? port : 0;
    SimI2cBus &b = i2c().buses[p];
    b.port = p;
    return b;
}

}  // namespace

void set_i2c_callback(I2cCallback cb)
{
    i2c().cb = cb;
    fast_chips_off();  // a new set of simulators owns every address
}

void set_i2c_fault(uint8_t port, uint8_t addr, int fault)
{
    SimI2cBus &b = bus(port);
    if (fault == fault_stuck_sda || fault == fault_stuck_sda_hard) {
        b.port_fault = fault;
        return;
    }
    if (fault == fault_none) b.port_fault = fault_none;
    b.faults[addr & 0x7F] = fault;
}

void clear_i2c_faults()
{
    for (auto &b : i2c().buses) {
        b.port_fault = fault_none;
        for (int &f : b.faults) f = fault_none;
    }
}

void reset_i2c_counters()
{
    for (auto &b : i2c().buses) b.reset_counts();
}

I2cStats i2c_stats(uint8_t port) { return bus(port).stats; }

void set_device_timing(bool on) { i2c().timing = on; }
double take_device_time_ns()
{
    const double t = i2c().device_ns;
    i2c().device_ns = 0.0;
    return t;
}

}  // namespace ah::sim

namespace ah::hal {
I2cBus &i2c_bus(I2cPort port)
{
    return sim::bus(static_cast<uint8_t>(port));
}
}  // namespace ah::hal
