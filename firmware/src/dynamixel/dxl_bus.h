// dxl_bus.h — Protocol 2.0 master transactions over a half-duplex UART, one at a
// time and never blocking: start_*() queues the instruction packet, poll(now) reads
// what has arrived and reports Busy / Done / Timeout. Each attempt has a deadline
// computed from the baud rate, the servos' Return Delay Time and a margin; missing
// replies are retried (a SYNC_READ is re-sent for the missing IDs only).
//
// Time comes in as an argument (microseconds, wrapping), so the same code runs on the
// Teensy, in SITL and under pytest with simulated time.
#pragma once

#include <cstddef>
#include <cstdint>

#include "dynamixel/dxl_protocol.h"
#include "hal/uart.h"

namespace ah::dxl {

constexpr size_t kMaxServos = 8;
constexpr size_t kMaxReplyData = 64;

struct BusConfig {
    uint32_t return_delay_us = 500;  // the servos' Return Delay Time (2 us units x 2)
    uint32_t margin_us = 300;        // per attempt, for interrupt latency and clock error
    uint8_t retries = 1;             // extra attempts after a timeout
};

struct Reply {
    bool received = false;
    uint8_t id = 0;
    uint8_t error = 0;  // status error byte (bit 7 alert)
    uint16_t len = 0;
    uint8_t data[kMaxReplyData] = {};
};

struct BusStats {
    uint32_t transactions = 0;
    uint32_t completed = 0;
    uint32_t timeouts = 0;   // transactions that failed after all retries
    uint32_t retries = 0;    // attempts re-sent
    uint32_t tx_overflow = 0;
    uint32_t unexpected = 0; // status packets from an ID not asked or duplicated
    uint32_t wrong_length = 0;
};

enum class BusState : uint8_t { Idle, Busy, Done, Timeout };

class Bus {
public:
    explicit Bus(hal::Uart &uart) : uart_(uart) {}
    void configure(const BusConfig &cfg) { cfg_ = cfg; }
    const BusConfig &config() const { return cfg_; }

    // Each returns false (and starts nothing) if a transaction is still busy or the
    // request is malformed. Broadcast writes and SYNC_WRITE expect no reply: they are
    // Done once the last byte has left the wire.
    bool start_ping(uint8_t id, uint32_t now_us);
    bool start_read(uint8_t id, uint16_t addr, uint16_t len, uint32_t now_us);
    bool start_write(uint8_t id, uint16_t addr, const uint8_t *data, uint16_t len, uint32_t now_us);
    bool start_sync_read(uint16_t addr, uint16_t len, const uint8_t *ids, size_t n, uint32_t now_us);
    bool start_sync_write(uint16_t addr, uint16_t len, const uint8_t *ids, const uint8_t *data, size_t n,
                          uint32_t now_us);

    BusState poll(uint32_t now_us);
    BusState state() const { return state_; }
    // Done/Timeout -> Idle (the replies stay readable until the next start).
    void acknowledge() { if (state_ != BusState::Busy) state_ = BusState::Idle; }
    // Abandons whatever is under way (the UART was re-begun or handed to someone else).
    void abort() { state_ = BusState::Idle; }

    size_t n_expected() const { return n_expected_; }
    const Reply &reply(size_t k) const { return replies_[k]; }
    const BusStats &stats() const { return stats_; }
    const ParserStats &parser_stats() const { return parser_.stats(); }
    // The last packet handed to the UART (for tests and logging).
    const uint8_t *last_tx() const { return tx_; }
    size_t last_tx_len() const { return tx_len_; }

private:
    enum class Kind : uint8_t { Ping, Read, Write, SyncRead, SyncWrite };
    bool begin(Kind kind, uint8_t id, uint16_t addr, uint16_t len, const uint8_t *ids, size_t n);
    bool send_attempt(uint32_t now_us);
    void take(const StatusPacket &p);

    hal::Uart &uart_;
    BusConfig cfg_;
    StatusParser parser_;
    BusState state_ = BusState::Idle;
    Kind kind_ = Kind::Ping;
    uint8_t id_ = 0;
    uint16_t addr_ = 0, len_ = 0;
    uint8_t ids_[kMaxServos] = {};
    size_t n_expected_ = 0;
    size_t reply_len_ = 0;  // parameters expected in each reply
    Reply replies_[kMaxServos];
    uint8_t write_data_[kMaxPacket] = {};
    size_t write_len_ = 0;
    uint8_t attempts_ = 0;
    uint32_t start_us_ = 0, budget_us_ = 0;
    uint8_t tx_[kMaxPacket] = {};
    size_t tx_len_ = 0;
    BusStats stats_;
};

}  // namespace ah::dxl
