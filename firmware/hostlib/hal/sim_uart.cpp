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

void SimUart::advance(uint32_t now_us)
{
    now_ns_ = to_ns(now_us);
    now_ = now_us;
    const uint64_t bt = byte_ns();
    uint8_t b;
    while (!tx_.empty() && tx_free_ns_ + bt <= now_ns_) {
        tx_.pop(&b);
        wire_.push(b);
        tx_free_ns_ += bt;
    }
    while (!rx_pending_.empty() && rx_next_ns_ <= now_ns_) {
        rx_pending_.pop(&b);
        if (!rx_.push(b)) ++rx_overflows_;
        rx_next_ns_ += bt;
    }
}

size_t SimUart::push_rx(const uint8_t *data, size_t n, uint32_t start_us)
{
    const uint64_t first = to_ns(start_us) + byte_ns();
    if (rx_pending_.empty() && first > rx_next_ns_) rx_next_ns_ = first;
    return rx_pending_.write(data, n);
}

}  // namespace ah::hostlib
