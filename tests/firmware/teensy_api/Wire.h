// Wire.h — host stand-in for Teensyduino's Wire (libraries/Wire/WireIMXRT.h), with
// the Teensy 4 library's result codes: endTransmission() 0 ok, 2 NACK, 4 bus not
// idle / arbitration / timeout, 5 FIFO error; requestFrom() the byte count, or 4
// when the bus was not idle (receive buffer left as it was).
#pragma once

#include <cstddef>
#include <cstdint>

class TwoWire {
public:
    void begin() { ++fake_begins; }
    void setClock(uint32_t hz) { fake_clock = hz; }
    void beginTransmission(uint8_t address) { fake_addr = address; fake_tx_len = 0; }
    size_t write(const uint8_t *data, size_t n);
    uint8_t endTransmission(uint8_t sendStop);
    uint8_t requestFrom(uint8_t address, uint8_t quantity, uint8_t sendStop);
    int available() { return static_cast<int>(rx_len_ - rx_pos_); }
    int read() { return rx_pos_ < rx_len_ ? rx_[rx_pos_++] : -1; }

    // script: the next endTransmission() code; the next requestFrom() behaviour
    enum class Rx : uint8_t { all, short_by_two, not_idle };
    uint8_t fake_end_code = 0;
    Rx fake_rx = Rx::all;
    uint8_t fake_data[32] = {};
    uint8_t fake_addr = 0;
    size_t fake_tx_len = 0;
    uint32_t fake_clock = 0;
    int fake_begins = 0;

private:
    uint8_t rx_[32] = {};
    size_t rx_len_ = 0, rx_pos_ = 0;
};

extern TwoWire Wire, Wire1, Wire2;
