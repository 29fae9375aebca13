// i2c_teensy.cpp — hal::I2cBus over Teensyduino's Wire / Wire1 / Wire2 (Teensy 4.0,
// LPI2C1/3/4; pins in docs/sensors.md). Teensyduino only; not built by `make target`.
//
// Result codes of the Teensy 4 Wire library (libraries/Wire/WireIMXRT.cpp), which
// differ from the generic Arduino Wire API:
//   endTransmission(): 0 ok, 2 NACK (address or data: it does not tell them
//     apart, and never returns 3), 4 bus not idle within 16 ms / arbitration lost /
//     clock stretched or no progress for 50 ms, 5 FIFO error; 1 ("too long") cannot
//     happen here because transfers are capped at kMaxTransfer.
//   requestFrom(): the number of bytes received, or 4 when the bus was not idle
//     within 16 ms. A 4-byte read on a stuck bus therefore "returns 4": the
//     receive buffer is left as it was (available() is 0 here, since every read
//     drains it), which is how that case is told apart from four good bytes.
// Each code is counted in counters().wire_code. The library gives up by itself
// after ~50 ms; timeout_us is checked against the elapsed time afterwards, so a
// call blocks at most min(transfer time, those library limits) and reports
// timeout when it took longer than asked.
#include <Arduino.h>
#include <Wire.h>

#include "hal/i2c.h"

namespace ah::hal {
namespace {

// counters().wire_code slots beyond the endTransmission codes
constexpr uint8_t kCodeShortRead = 6, kCodeStaleCount = 7;

class TeensyI2c final : public I2cBus {
public:
    TeensyI2c(TwoWire &wire, uint8_t sda, uint8_t scl) : wire_(wire), sda_(sda), scl_(scl) {}

    void start()
    {
        if (started_) return;
        wire_.begin();
        wire_.setClock(clock_hz_);
        started_ = true;
    }

    I2cStatus transfer(uint8_t addr7, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx,
                       uint32_t timeout_us) override
    {
        return tally(transfer_once(addr7, tx, ntx, rx, nrx, timeout_us));
    }

    I2cStatus transfer_once(uint8_t addr7, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx,
                            uint32_t timeout_us)
    {
        if (addr7 > 0x7F || ntx > kMaxTransfer || nrx > kMaxTransfer || (ntx && !tx) || (nrx && !rx))
            return I2cStatus::bad_arg;
        start();
        const uint32_t t0 = ::micros();
        if (ntx || !nrx) {  // a write, the register pointer of a read, or an address probe
            wire_.beginTransmission(addr7);
            if (ntx && wire_.write(tx, ntx) != ntx) return I2cStatus::bad_arg;
            const uint8_t rc = wire_.endTransmission(nrx ? 0 : 1);  // repeated START before a read
            if (rc != 0) {
                ++counters_.wire_code[rc < kCodeShortRead ? rc : 0];
                return end_transmission_status(rc, t0, timeout_us);
            }
        }
        if (nrx) {
            while (wire_.available() > 0) (void)wire_.read();  // nothing stale can pass for new data
            const uint8_t got = wire_.requestFrom(addr7, static_cast<uint8_t>(nrx), static_cast<uint8_t>(1));
            const int have = wire_.available();
            if (got != nrx || have != static_cast<int>(nrx)) {
                const bool stale_count = have <= 0 && got == 4;  // "bus not idle", not a byte count
                ++counters_.wire_code[stale_count ? kCodeStaleCount : kCodeShortRead];
                while (wire_.available() > 0) (void)wire_.read();
                if (stale_count) return busy_status(t0, timeout_us);
                return classify(true, t0, timeout_us);
            }
            for (uint16_t i = 0; i < nrx; ++i) rx[i] = static_cast<uint8_t>(wire_.read());
        }
        if (::micros() - t0 > timeout_us) return I2cStatus::timeout;
        return I2cStatus::ok;
    }

    I2cStatus recover() override
    {
        // Take the pins as GPIO: clock SCL until the slave lets SDA go (at most 9
        // clocks: the rest of its byte + ACK), then a STOP (SDA low -> high while SCL
        // is high), then hand the pins back to the LPI2C (begin() re-muxes them).
        // Bit-banged at ~100 kHz: ~100 us of busy-wait, only after bus_stuck.
        pinMode(sda_, INPUT_PULLUP);
        pinMode(scl_, OUTPUT_OPENDRAIN);
        digitalWrite(scl_, HIGH);
        delayMicroseconds(5);
        for (int i = 0; i < 9 && digitalRead(sda_) == LOW; ++i) {
            digitalWrite(scl_, LOW);
            delayMicroseconds(5);
            digitalWrite(scl_, HIGH);
            delayMicroseconds(5);
        }
        pinMode(sda_, OUTPUT_OPENDRAIN);
        digitalWrite(sda_, LOW);
        delayMicroseconds(5);
        digitalWrite(scl_, HIGH);
        delayMicroseconds(5);
        digitalWrite(sda_, HIGH);
        delayMicroseconds(5);
        pinMode(sda_, INPUT_PULLUP);
        const bool free = digitalRead(sda_) == HIGH;
        started_ = false;
        start();
        return free ? I2cStatus::ok : I2cStatus::bus_stuck;
    }

    void set_clock(uint32_t hz) override
    {
        clock_hz_ = hz;
        if (started_) wire_.setClock(hz);
    }

private:
    I2cStatus end_transmission_status(uint8_t rc, uint32_t t0, uint32_t timeout_us) const
    {
        switch (rc) {
        case 1: return I2cStatus::bad_arg;                   // more data than the buffer holds
        case 2: case 3: return classify(true, t0, timeout_us);  // NACK
        case 4: return busy_status(t0, timeout_us);          // not idle, arbitration, stretched clock
        default: return classify(false, t0, timeout_us);     // 5 FIFO error, or a code this Wire never had
        }
    }
    // Wire folds "bus busy", "arbitration lost" and its own timeouts into code 4;
    // a low SDA line (the pad input stays readable while muxed to the LPI2C) tells
    // a stuck bus apart.
    I2cStatus busy_status(uint32_t t0, uint32_t timeout_us) const { return classify(false, t0, timeout_us); }
    I2cStatus classify(bool nak, uint32_t t0, uint32_t timeout_us) const
    {
        if (digitalRead(sda_) == LOW) return I2cStatus::bus_stuck;
        if (::micros() - t0 > timeout_us) return I2cStatus::timeout;
        return nak ? I2cStatus::nak : I2cStatus::timeout;
    }

    TwoWire &wire_;
    uint8_t sda_, scl_;
    uint32_t clock_hz_ = 400000;
    bool started_ = false;
};

TeensyI2c g_wire(Wire, 18, 19);
TeensyI2c g_wire1(Wire1, 17, 16);
TeensyI2c g_wire2(Wire2, 25, 24);

}  // namespace

I2cBus &i2c_bus(I2cPort port)
{
    switch (port) {
    case I2cPort::wire1: return g_wire1;
    case I2cPort::wire2: return g_wire2;
    case I2cPort::wire: break;
    }
    return g_wire;
}

}  // namespace ah::hal
