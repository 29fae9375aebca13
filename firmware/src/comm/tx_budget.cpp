// tx_budget.cpp — token bucket in integer micro-bytes (bytes * 1e6) so that 60 s of
// refills at any rate add up exactly.
#include "comm/tx_budget.h"

namespace ah::comm {

void TxBudget::configure(uint32_t bytes_per_s, uint32_t burst_bytes, uint32_t now_us)
{
    rate_ = bytes_per_s;
    cap_ = static_cast<uint64_t>(burst_bytes) * 1000000u;
    tokens_ = cap_;
    last_us_ = now_us;
}

void TxBudget::set_rate(uint32_t bytes_per_s, uint32_t burst_bytes)
{
    rate_ = bytes_per_s;
    cap_ = static_cast<uint64_t>(burst_bytes) * 1000000u;
    if (tokens_ > cap_) tokens_ = cap_;
}

void TxBudget::refill(uint32_t now_us)
{
    const uint32_t dt = now_us - last_us_;
    last_us_ = now_us;
    if (rate_ == 0) return;
    const uint64_t add = static_cast<uint64_t>(dt) * rate_;  // us * bytes/s = micro-bytes
    tokens_ = (cap_ - tokens_ < add) ? cap_ : tokens_ + add;
}

uint32_t TxBudget::available() const
{
    if (rate_ == 0) return 0xFFFFFFFFu;
    return static_cast<uint32_t>(tokens_ / 1000000u);
}

void TxBudget::consume(uint32_t n)
{
    if (rate_ == 0) return;
    const uint64_t cost = static_cast<uint64_t>(n) * 1000000u;
    tokens_ = tokens_ > cost ? tokens_ - cost : 0;
}

}  // namespace ah::comm
