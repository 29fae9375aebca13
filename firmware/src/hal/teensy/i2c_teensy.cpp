// i2c_teensy.cpp — hal::I2cBus over Teensyduino's Wire / Wire1 / Wire2 (Teensy 4.0,
// LPI2C1/3/4; pins from HARDWARE.md §9). Teensyduino only; not built by `make target`.
//
// Limits of the Teensyduino Wire library (WireIMXRT.cpp) this layer cannot change:
// endTransmission()/requestFrom() give up by themselves after ~50 ms (16 ms waiting
// for an idle bus), and report NAK and timeouts as the codes 2 and 4. timeout_us is
// checked against the elapsed time afterwards, so on the real bus a call blocks at
// most min(transfer time, those library limits) and reports timeout when it took
// longer than asked.
#include <Arduino.h>
#include <Wire.h>

#include "hal/i2c.h"

namespace ah::hal {
namespace {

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
        if (addr7 > 0x7F || ntx > kMaxTransfer || nrx > kMaxTransfer || (ntx && !tx) || (nrx && !rx))
            return I2cStatus::bad_arg;
        start();
        const uint32_t t0 = ::micros();
        if (ntx || !nrx) {  // a write, the register pointer of a read, or an address probe
            wire_.beginTransmission(addr7);
            if (ntx && wire_.write(tx, ntx) != ntx) return I2cStatus::bad_arg;
            const uint8_t rc = wire_.endTransmission(nrx ? false : true);  // repeated START before a read
            if (rc != 0) return classify(rc == 2 || rc == 3, t0, timeout_us);
        }
        if (nrx) {
            const uint8_t got = wire_.requestFrom(addr7, static_cast<uint8_t>(nrx), static_cast<uint8_t>(1));
            if (got != nrx) {
                while (wire_.available()) (void)wire_.read();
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
    // Wire folds "bus busy", "arbitration lost" and its own timeouts into code 4;
    // a low SDA line (the pad input stays readable while muxed to the LPI2C) tells
    // a stuck bus apart.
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
