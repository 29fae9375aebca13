// sim_mem_io.h — host-only stand-ins, in memory, for what a link's UART and the
// Teensy's EEPROM give the firmware: a byte-stream link as two queues (the
// firmware's side and the caller's side) and a parameter storage. Shared by the
// flight application's surface (app_api.cpp) and the MAVLink node's (mavlink_api.cpp).
// Fixed sizes, no heap.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "comm/byte_link.h"
#include "mavlink/storage.h"

namespace ah::hostlib {

template <size_t RX, size_t TX>
struct MemLink final : comm::ByteLink {
    static constexpr size_t kRx = RX, kTx = TX;
    uint8_t rx[RX];
    size_t rx_len = 0, rx_pos = 0;
    uint8_t tx[TX];
    size_t tx_len = 0;
    size_t limit = 0;  // transmit capacity the firmware sees (0 = the whole buffer)

    size_t read(uint8_t *buf, size_t n) override
    {
        const size_t k = (rx_len - rx_pos) < n ? (rx_len - rx_pos) : n;
        std::memcpy(buf, rx + rx_pos, k);
        rx_pos += k;
        if (rx_pos == rx_len) rx_pos = rx_len = 0;
        return k;
    }
    size_t write(const uint8_t *buf, size_t n) override
    {
        if (n > tx_space()) return 0;
        std::memcpy(tx + tx_len, buf, n);
        tx_len += n;
        return n;
    }
    size_t tx_space() const override
    {
        const size_t cap = limit ? limit : TX;
        return tx_len < cap ? cap - tx_len : 0;
    }
    uint32_t line_baud = 0;  // what the firmware opened the "UART" at (0: never)
    bool set_baud(uint32_t b) override
    {
        line_baud = b;
        return true;
    }
    uint32_t baud() const override { return line_baud; }
    // Room for received bytes (after compacting what was read).
    size_t rx_free() const { return RX - (rx_len - rx_pos); }
    // The caller's bytes into the receive queue: as many as fit.
    size_t feed(const uint8_t *d, size_t n)
    {
        if (rx_pos > 0) {  // compact before appending
            std::memmove(rx, rx + rx_pos, rx_len - rx_pos);
            rx_len -= rx_pos;
            rx_pos = 0;
        }
        const size_t k = n < RX - rx_len ? n : RX - rx_len;
        std::memcpy(rx + rx_len, d, k);
        rx_len += k;
        return k;
    }
    // What the firmware sent, oldest first, up to cap bytes.
    size_t take(uint8_t *out, size_t cap)
    {
        const size_t k = tx_len < cap ? tx_len : cap;
        std::memcpy(out, tx, k);
        std::memmove(tx, tx + k, tx_len - k);
        tx_len -= k;
        return k;
    }
};

template <size_t N>
struct MemStorage final : mav::Storage {
    uint8_t bytes[N] = {};
    size_t size() const override { return N; }
    bool read(size_t o, uint8_t *b, size_t n) override
    {
        if (o > N || n > N - o) return false;
        std::memcpy(b, bytes + o, n);
        return true;
    }
    bool write(size_t o, const uint8_t *b, size_t n) override
    {
        if (o > N || n > N - o) return false;
        std::memcpy(bytes + o, b, n);
        return true;
    }
};

}  // namespace ah::hostlib
