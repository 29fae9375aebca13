// dxl_bus.cpp — non-blocking Protocol 2.0 transactions (see dxl_bus.h).
#include "dynamixel/dxl_bus.h"

#include <cstring>

namespace ah::dxl {

bool Bus::begin(Kind kind, uint8_t id, uint16_t addr, uint16_t len, const uint8_t *ids, size_t n)
{
    if (state_ == BusState::Busy || n > kMaxServos) return false;
    kind_ = kind;
    id_ = id;
    addr_ = addr;
    len_ = len;
    n_expected_ = n;
    for (size_t k = 0; k < n; ++k) ids_[k] = ids[k];
    for (size_t k = 0; k < kMaxServos; ++k) replies_[k] = Reply{};
    attempts_ = 0;
    ++stats_.transactions;
    return true;
}

bool Bus::start_ping(uint8_t id, uint32_t now_us)
{
    if (id > kMaxId) return false;  // broadcast ping gathers a variable set: not used
    if (!begin(Kind::Ping, id, 0, 0, &id, 1)) return false;
    reply_len_ = 3;  // model number (2) + firmware version
    return send_attempt(now_us);
}

bool Bus::start_read(uint8_t id, uint16_t addr, uint16_t len, uint32_t now_us)
{
    if (id > kMaxId || len == 0 || len > kMaxReplyData) return false;
    if (!begin(Kind::Read, id, addr, len, &id, 1)) return false;
    reply_len_ = len;
    return send_attempt(now_us);
}

bool Bus::start_write(uint8_t id, uint16_t addr, const uint8_t *data, uint16_t len, uint32_t now_us)
{
    if ((id > kMaxId && id != kBroadcastId) || len == 0 || len > kMaxPacket - 16) return false;
    const size_t n = (id == kBroadcastId) ? 0 : 1;
    if (!begin(Kind::Write, id, addr, len, &id, n)) return false;
    std::memcpy(write_data_, data, len);
    write_len_ = len;
    reply_len_ = 0;
    return send_attempt(now_us);
}

bool Bus::start_sync_read(uint16_t addr, uint16_t len, const uint8_t *ids, size_t n, uint32_t now_us)
{
    if (n == 0 || len == 0 || len > kMaxReplyData) return false;
    for (size_t k = 0; k < n; ++k)
        if (ids[k] > kMaxId) return false;
    if (!begin(Kind::SyncRead, kBroadcastId, addr, len, ids, n)) return false;
    reply_len_ = len;
    return send_attempt(now_us);
}

bool Bus::start_sync_write(uint16_t addr, uint16_t len, const uint8_t *ids, const uint8_t *data, size_t n,
                           uint32_t now_us)
{
    if (n == 0 || len == 0 || n * len > sizeof write_data_) return false;
    uint8_t tmp_ids[kMaxServos];
    if (n > kMaxServos) return false;
    for (size_t k = 0; k < n; ++k) {
        if (ids[k] > kMaxId) return false;
        tmp_ids[k] = ids[k];
    }
    if (!begin(Kind::SyncWrite, kBroadcastId, addr, len, tmp_ids, n)) return false;
    std::memcpy(write_data_, data, n * len);
    write_len_ = n * len;
    n_expected_ = 0;  // no status packets for a sync write
    reply_len_ = 0;
    return send_attempt(now_us);
}

// Builds the packet for this attempt (a retried SYNC_READ asks only the servos that
// have not answered), queues it, and sets the attempt's time budget.
bool Bus::send_attempt(uint32_t now_us)
{
    uint8_t missing[kMaxServos];
    size_t n_missing = 0;
    for (size_t k = 0; k < n_expected_; ++k)
        if (!replies_[k].received) missing[n_missing++] = ids_[k];

    switch (kind_) {
    case Kind::Ping: tx_len_ = build_ping(tx_, sizeof tx_, id_); break;
    case Kind::Read: tx_len_ = build_read(tx_, sizeof tx_, id_, addr_, len_); break;
    case Kind::Write: tx_len_ = build_write(tx_, sizeof tx_, id_, addr_, write_data_, len_); break;
    case Kind::SyncRead: tx_len_ = build_sync_read(tx_, sizeof tx_, addr_, len_, missing, n_missing); break;
    case Kind::SyncWrite: tx_len_ = build_sync_write(tx_, sizeof tx_, addr_, len_, ids_, write_data_, write_len_ / len_); break;
    }
    if (tx_len_ == 0 || uart_.write_space() < tx_len_) {
        ++stats_.tx_overflow;
        state_ = BusState::Timeout;
        return false;
    }
    uart_.discard_input();  // stale bytes belong to nobody
    parser_.reset();
    parser_.set_max_params(reply_len_ + 1 < kMaxStatusParams ? reply_len_ : kMaxStatusParams);
    uart_.write(tx_, tx_len_);
    ++attempts_;
    // Budget: our packet, then each servo's return delay and status packet
    // (11 + data bytes; stuffing adds at most a few) in turn, plus the margin.
    const uint32_t bt = uart_.byte_time_us();
    uint32_t budget = static_cast<uint32_t>(tx_len_) * bt + cfg_.margin_us;
    budget += static_cast<uint32_t>(n_missing) * (cfg_.return_delay_us + (11u + reply_len_ + 4u) * bt);
    budget_us_ = budget;
    start_us_ = now_us;
    state_ = BusState::Busy;
    return true;
}

void Bus::take(const StatusPacket &p)
{
    for (size_t k = 0; k < n_expected_; ++k) {
        if (ids_[k] != p.id || replies_[k].received) continue;
        // A servo that refuses the instruction answers with the error and no data.
        const bool refusal = (p.error & 0x7F) != 0 && p.n_params == 0;
        if (p.n_params != reply_len_ && !refusal) {
            ++stats_.wrong_length;
            return;
        }
        Reply &r = replies_[k];
        r.received = true;
        r.id = p.id;
        r.error = p.error;
        r.len = p.n_params;
        std::memcpy(r.data, p.params, p.n_params < kMaxReplyData ? p.n_params : kMaxReplyData);
        return;
    }
    ++stats_.unexpected;
}

BusState Bus::poll(uint32_t now_us)
{
    if (state_ != BusState::Busy) return state_;
    uint8_t chunk[32];
    size_t n;
    while ((n = uart_.read(chunk, sizeof chunk)) > 0) {
        for (size_t k = 0; k < n; ++k) {
            parser_.push(chunk[k]);
            while (parser_.poll()) take(parser_.packet());
        }
    }
    size_t got = 0;
    for (size_t k = 0; k < n_expected_; ++k) got += replies_[k].received ? 1u : 0u;
    if (got == n_expected_) {
        // No-reply instructions are done when the bus is released again.
        if (n_expected_ == 0 && !uart_.tx_complete()) {
            if (static_cast<uint32_t>(now_us - start_us_) <= budget_us_) return state_;
        } else {
            ++stats_.completed;
            state_ = BusState::Done;
            return state_;
        }
    }
    if (static_cast<uint32_t>(now_us - start_us_) <= budget_us_) return state_;
    if (attempts_ <= cfg_.retries && uart_.tx_complete()) {
        ++stats_.retries;
        if (send_attempt(now_us)) return state_;
    }
    ++stats_.timeouts;
    state_ = BusState::Timeout;
    return state_;
}

}  // namespace ah::dxl
