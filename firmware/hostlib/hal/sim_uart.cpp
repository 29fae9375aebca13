// sim_uart.cpp — host UART with byte timing (see sim_uart.h).
#include "sim_uart.h"

#include "hal/lpuart_baud.h"

namespace ah::hostlib {

bool SimUart::begin(const hal::UartConfig &cfg)
{
    // Same rule as the Teensy LPUART: rates it cannot make within 3 % are refused.
    if (!hal::lpuart_baud_ok(cfg.baud)) return false;
    baud_ = cfg.baud;
    tx_.clear();
    rx_.clear();
    rx_pending_.clear();
    tx_free_ns_ = rx_next_ns_ = now_ns_;
    return true;
}

size_t SimUart::write(const uint8_t *data, size_t n)
{
    if (tx_.empty() && tx_free_ns_ < now_ns_) tx_free_ns_ = now_ns_;  // idle line: starts now
    return tx_.write(data, n);
}

bool SimUart::tx_complete() const { return tx_.empty() && tx_free_ns_ <= now_ns_; }

// The bytes whose time has come move in blocks, as many as the byte-at-a-time loop
// (transmit: while tx_free + bt <= now; receive: while rx_next <= now) would have moved,
// with the same clocks after: k whole byte times, counted by one division.
void SimUart::advance(uint32_t now_us)
{
    now_ns_ = to_ns(now_us);
    now_ = now_us;
    const uint64_t bt = byte_ns();
    uint8_t buf[kRing];  // a ring never holds more
    if (!tx_.empty() && tx_free_ns_ + bt <= now_ns_) {
        const uint64_t due = (now_ns_ - tx_free_ns_) / bt;
        const size_t k = tx_.read(buf, due < tx_.size() ? static_cast<size_t>(due) : tx_.size());
        (void)wire_.write(buf, k);  // a full wire drops the rest, as push did
        tx_free_ns_ += k * bt;
    }
    if (!rx_pending_.empty() && rx_next_ns_ <= now_ns_) {
        const uint64_t due = (now_ns_ - rx_next_ns_) / bt + 1;
        const size_t k = rx_pending_.read(buf, due < rx_pending_.size() ? static_cast<size_t>(due) : rx_pending_.size());
        rx_overflows_ += static_cast<uint32_t>(k - rx_.write(buf, k));
        rx_next_ns_ += k * bt;
    }
}

size_t SimUart::push_rx(const uint8_t *data, size_t n, uint32_t start_us)
{
    const uint64_t first = to_ns(start_us) + byte_ns();
    if (rx_pending_.empty() && first > rx_next_ns_) rx_next_ns_ = first;
    return rx_pending_.write(data, n);
}

}  // namespace ah::hostlib
