// sim_uart.h — host implementation of hal::Uart: the firmware side behaves like the
// Teensy port, the far side is a byte stream a test or simulator drives with
// simulated time. Bytes leave at the baud rate (10 bits each, 8N1); the RS485 driver
// counts as released once the last one has left; bytes pushed in by the far side
// arrive one byte time apart, starting when it says. Half duplex: the receiver sees
// nothing of our own transmission (DE and /RE tied, as on the SP3485 board).
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/byte_ring.h"
#include "hal/uart.h"

namespace ah::hostlib {

class SimUart final : public hal::Uart {
public:
    bool begin(const hal::UartConfig &cfg) override;
    uint32_t baud() const override { return baud_; }
    size_t write(const uint8_t *data, size_t n) override;
    size_t write_space() const override { return tx_.space(); }
    bool tx_complete() const override;
    size_t read(uint8_t *out, size_t n) override { return rx_.read(out, n); }
    size_t available() const override { return rx_.size(); }
    void discard_input() override { rx_.clear(); }

    // ---- far side (simulation)
    // Moves time forward: transmitted bytes go onto the wire, scheduled bytes arrive.
    void advance(uint32_t now_us);
    // Bytes that have completely left our transmitter.
    size_t take_wire(uint8_t *out, size_t n) { return wire_.read(out, n); }
    // Schedules bytes to arrive back-to-back, the first one completing one byte time
    // after start_us (or after the bytes already scheduled). Returns bytes accepted.
    size_t push_rx(const uint8_t *data, size_t n, uint32_t start_us);
    uint32_t now() const { return now_; }
    uint32_t rx_overflows() const { return rx_overflows_; }

private:
    uint64_t byte_ns() const { return baud_ ? 10000000000ull / baud_ : 1000u; }  // exact at 1-4 Mbps
    uint64_t to_ns(uint32_t t_us) const { return now_ns_ + static_cast<int64_t>(static_cast<int32_t>(t_us - now_)) * 1000; }

    uint32_t baud_ = 0;
    uint32_t now_ = 0;          // last advance() [us, wrapping like hal::micros]
    uint64_t now_ns_ = 0;       // the same instant, unwrapped, in ns (byte times are 2.5 us at 4 Mbps)
    uint64_t tx_free_ns_ = 0;   // when the transmitter finishes its current byte
    uint64_t rx_next_ns_ = 0;   // when the next scheduled byte has fully arrived
    static constexpr size_t kRing = 1024;
    hal::ByteRing<kRing> tx_, wire_, rx_, rx_pending_;
    uint32_t rx_overflows_ = 0;
};

}  // namespace ah::hostlib
