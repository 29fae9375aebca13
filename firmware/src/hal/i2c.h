// i2c.h — I2C master access with bounded time and explicit error codes.
//
// One I2cBus object per port (Wire, Wire1, Wire2 on the Teensy 4.0, see
// PJRC Wire, WireIMXRT.cpp; docs/bringup.md); the platform (hal/teensy/ or the host sim HAL) provides them
// through i2c_bus(). Every transfer takes a timeout; no call waits longer than
// that (plus the bus recovery when it reports bus_stuck). No heap anywhere.
#pragma once

#include <cstdint>

namespace ah::hal {

enum class I2cStatus : uint8_t {
    ok = 0,
    nak = 1,        // address or data byte not acknowledged (device absent or busy)
    timeout = 2,    // the transfer did not finish within its timeout (clock stretched, arbitration)
    bus_stuck = 3,  // SDA held low: no START possible; call recover()
    bad_arg = 4,    // length beyond kMaxTransfer, null buffer
};

const char *i2c_status_name(I2cStatus s);

enum class I2cPort : uint8_t { wire = 0, wire1 = 1, wire2 = 2 };
constexpr uint8_t kI2cPortCount = 3;

// What one bus has done since start-up: every transfer counts once, by its outcome,
// so the flight code can report bus errors (SYS_STATUS errors_count2/3) whatever
// the driver did with them. wire_code counts the platform library's own result
// codes (Teensyduino Wire: endTransmission 1..5; 6 a short requestFrom; 7 a
// requestFrom that returned its "bus not idle" code 4 in place of a byte count).
struct I2cCounters {
    uint32_t transfers = 0;
    uint32_t nak = 0, timeout = 0, bus_stuck = 0, bad_arg = 0;
    uint32_t wire_code[8] = {};
    uint32_t errors() const { return nak + timeout + bus_stuck + bad_arg; }
};

class I2cBus {
public:
    const I2cCounters &counters() const { return counters_; }

    // Teensyduino's Wire buffers are 32 bytes; longer transfers are refused.
    static constexpr uint16_t kMaxTransfer = 32;

    // Write ntx bytes, then (repeated START) read nrx bytes, then STOP. ntx == 0 is
    // a pure read, nrx == 0 a pure write. Returns within timeout_us.
    virtual I2cStatus transfer(uint8_t addr7, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx,
                               uint32_t timeout_us) = 0;
    // Bus recovery: up to 9 SCL clocks until the slave releases SDA, then a STOP.
    // ok when SDA is high afterwards, bus_stuck otherwise.
    virtual I2cStatus recover() = 0;
    virtual void set_clock(uint32_t hz) = 0;

    // Register helpers (register pointer, then data).
    I2cStatus read_regs(uint8_t addr7, uint8_t reg, uint8_t *buf, uint16_t n, uint32_t timeout_us)
    {
        return transfer(addr7, &reg, 1, buf, n, timeout_us);
    }
    I2cStatus write_reg(uint8_t addr7, uint8_t reg, uint8_t value, uint32_t timeout_us)
    {
        const uint8_t b[2] = {reg, value};
        return transfer(addr7, b, 2, nullptr, 0, timeout_us);
    }

protected:
    // Implementations return every transfer's outcome through this.
    I2cStatus tally(I2cStatus s)
    {
        ++counters_.transfers;
        switch (s) {
        case I2cStatus::ok: break;
        case I2cStatus::nak: ++counters_.nak; break;
        case I2cStatus::timeout: ++counters_.timeout; break;
        case I2cStatus::bus_stuck: ++counters_.bus_stuck; break;
        case I2cStatus::bad_arg: ++counters_.bad_arg; break;
        }
        return s;
    }
    I2cCounters counters_;

    I2cBus() = default;
    ~I2cBus() = default;  // never deleted through the interface: the objects are static
};

// The platform's bus objects (Wire = wire, Wire1 = wire1, Wire2 = wire2).
I2cBus &i2c_bus(I2cPort port);

}  // namespace ah::hal
