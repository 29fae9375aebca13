// tx_budget.h — byte budget of a link: a token bucket filled at bytes_per_s (a UART
// at B baud, 8N1, carries B/10 bytes/s) and capped at `burst` bytes, so the MAVLink
// layer never queues more than the link carries. bytes_per_s == 0: unlimited (USB).
#pragma once

#include <cstdint>

namespace ah::comm {

class TxBudget {
public:
    void configure(uint32_t bytes_per_s, uint32_t burst_bytes, uint32_t now_us);
    // Change rate and burst keeping the tokens already there (clamped to the new
    // burst): reconfiguring never hands out extra bytes.
    void set_rate(uint32_t bytes_per_s, uint32_t burst_bytes);
    // A full bucket from now on (a link that just came up).
    void reset(uint32_t now_us)
    {
        tokens_ = cap_;
        last_us_ = now_us;
    }
    // Add what the link carried since the last call (unsigned time difference: wraps safely).
    void refill(uint32_t now_us);
    bool unlimited() const { return rate_ == 0; }
    // Whole bytes that may be sent now (a large number when unlimited).
    uint32_t available() const;
    // Spend n bytes (call only after checking available() >= n).
    void consume(uint32_t n);
    uint32_t bytes_per_s() const { return rate_; }

private:
    uint32_t rate_ = 0;       // bytes/s
    uint64_t cap_ = 0;        // burst in micro-bytes (bytes * 1e6)
    uint64_t tokens_ = 0;     // micro-bytes: exact integer accounting, no drift
    uint32_t last_us_ = 0;
};

}  // namespace ah::comm
