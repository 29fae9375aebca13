// dxl_protocol.cpp — Protocol 2.0 framing (see dxl_protocol.h).
#include "dynamixel/dxl_protocol.h"

#include <cstring>

namespace ah::dxl {
namespace {

// MSB-first table for polynomial 0x8005: table[i] = CRC of the byte i shifted in.
struct CrcTable {
    uint16_t v[256];
    constexpr CrcTable() : v()
    {
        for (unsigned i = 0; i < 256; ++i) {
            uint16_t c = static_cast<uint16_t>(i << 8);
            for (int k = 0; k < 8; ++k) c = static_cast<uint16_t>((c & 0x8000u) ? ((c << 1) ^ 0x8005u) : (c << 1));
            v[i] = c;
        }
    }
};
constexpr CrcTable kCrc;
static_assert(kCrc.v[1] == 0x8005, "CRC table");

inline uint8_t lo(uint16_t v) { return static_cast<uint8_t>(v & 0xFFu); }
inline uint8_t hi(uint16_t v) { return static_cast<uint8_t>(v >> 8); }

}  // namespace

uint16_t crc16(uint16_t crc, const uint8_t *data, size_t n)
{
    for (size_t k = 0; k < n; ++k) {
        const uint8_t i = static_cast<uint8_t>((crc >> 8) ^ data[k]);
        crc = static_cast<uint16_t>((crc << 8) ^ kCrc.v[i]);
    }
    return crc;
}

size_t build_packet(uint8_t *out, size_t cap, uint8_t id, uint8_t inst, const uint8_t *params, size_t n_params)
{
    if (cap > kMaxPacket) cap = kMaxPacket;
    if (kHeaderLen + 1 + n_params + 2 > cap) return 0;
    // The unstuffed length field takes part in the stuffing test: ROBOTIS checks
    // "FF FF FD" over the original bytes starting two before the instruction.
    const uint16_t len_unstuffed = static_cast<uint16_t>(n_params + 3);
    out[0] = 0xFF;
    out[1] = 0xFF;
    out[2] = 0xFD;
    out[3] = 0x00;
    out[4] = id;
    uint8_t prev2 = lo(len_unstuffed), prev1 = hi(len_unstuffed);  // original bytes before the current one
    size_t w = kHeaderLen;
    for (size_t k = 0; k <= n_params; ++k) {
        const uint8_t b = (k == 0) ? inst : params[k - 1];
        if (w + 1 + 2 > cap) return 0;
        out[w++] = b;
        if (b == 0xFD && prev1 == 0xFF && prev2 == 0xFF) {
            if (w + 1 + 2 > cap) return 0;
            out[w++] = 0xFD;  // FF FF FD -> FF FF FD FD
        }
        prev2 = prev1;
        prev1 = b;
    }
    const uint16_t len = static_cast<uint16_t>(w - kHeaderLen + 2);
    out[5] = lo(len);
    out[6] = hi(len);
    const uint16_t crc = crc16(0, out, w);
    out[w++] = lo(crc);
    out[w++] = hi(crc);
    return w;
}

size_t build_ping(uint8_t *out, size_t cap, uint8_t id) { return build_packet(out, cap, id, kPing, nullptr, 0); }

size_t build_read(uint8_t *out, size_t cap, uint8_t id, uint16_t addr, uint16_t len)
{
    const uint8_t p[4] = {lo(addr), hi(addr), lo(len), hi(len)};
    return build_packet(out, cap, id, kRead, p, 4);
}

size_t build_write(uint8_t *out, size_t cap, uint8_t id, uint16_t addr, const uint8_t *data, uint16_t len)
{
    uint8_t p[kMaxPacket];
    if (static_cast<size_t>(len) + 2 > sizeof p) return 0;
    p[0] = lo(addr);
    p[1] = hi(addr);
    if (len) std::memcpy(&p[2], data, len);
    return build_packet(out, cap, id, kWrite, p, static_cast<size_t>(len) + 2);
}

size_t build_sync_read(uint8_t *out, size_t cap, uint16_t addr, uint16_t len, const uint8_t *ids, size_t n)
{
    uint8_t p[kMaxPacket];
    if (n + 4 > sizeof p) return 0;
    p[0] = lo(addr);
    p[1] = hi(addr);
    p[2] = lo(len);
    p[3] = hi(len);
    for (size_t k = 0; k < n; ++k) p[4 + k] = ids[k];
    return build_packet(out, cap, kBroadcastId, kSyncRead, p, n + 4);
}

size_t build_sync_write(uint8_t *out, size_t cap, uint16_t addr, uint16_t len, const uint8_t *ids,
                        const uint8_t *data, size_t n)
{
    uint8_t p[kMaxPacket];
    const size_t np = 4 + n * (static_cast<size_t>(len) + 1);
    if (np > sizeof p) return 0;
    p[0] = lo(addr);
    p[1] = hi(addr);
    p[2] = lo(len);
    p[3] = hi(len);
    size_t w = 4;
    for (size_t k = 0; k < n; ++k) {
        p[w++] = ids[k];
        for (size_t j = 0; j < len; ++j) p[w++] = data[k * len + j];
    }
    return build_packet(out, cap, kBroadcastId, kSyncWrite, p, np);
}

// ---------------------------------------------------------------- parser

void StatusParser::set_max_params(size_t max_params)
{
    max_params_ = max_params > kMaxStatusParams ? kMaxStatusParams : max_params;
    front_total_ = 0;  // the length rule changed: judge the front candidate again
}

void StatusParser::reset()
{
    len_ = 0;
    forget_inner();
}

void StatusParser::push(uint8_t b)
{
    // poll() is called until false after every push, so the buffer only ever holds
    // an incomplete candidate shorter than kMaxPacket; this is a guard, not a path.
    if (len_ == sizeof buf_) drop_front();
    buf_[len_++] = b;
}

// Drops the first byte and everything up to the next 0xFF (a header can only start
// there).
void StatusParser::drop_front()
{
    size_t k = 1;
    while (k < len_ && buf_[k] != 0xFF) ++k;
    stats_.bytes_skipped += static_cast<uint32_t>(k);
    std::memmove(buf_, buf_ + k, len_ - k);
    len_ -= k;
    forget_inner();
}

// Length field of a candidate at buf_[at] (header already matched), or 0 if the
// reserved byte, ID or length rule it out.
size_t StatusParser::candidate_total(size_t at) const
{
    if (buf_[at + 3] != 0x00) return 0;  // FF FF FD FD is stuffed data, anything else is not a header
    const uint8_t id = buf_[at + 4];
    const size_t plen = static_cast<size_t>(buf_[at + 5]) | (static_cast<size_t>(buf_[at + 6]) << 8);
    // Stuffing adds at most one byte per three, so this bounds the wire length; the
    // exact parameter count is checked after removing the stuffing.
    const size_t max_len = max_params_ + 4 + (max_params_ + 1) / 3 + 1;
    if ((id > kMaxId && id != kBroadcastId) || plen < 4 || plen > max_len || kHeaderLen + plen > sizeof buf_) return 0;
    return kHeaderLen + plen;
}

bool StatusParser::poll()
{
    // the usual call: one more byte of a reply whose header was judged already
    if (front_total_ != 0 && len_ < front_total_) return take_inner_packet();
    while (len_ > 0) {
        if (buf_[0] != 0xFF) { drop_front(); continue; }
        if (len_ < 3) return false;
        if (buf_[1] != 0xFF || buf_[2] != 0xFD) { drop_front(); continue; }
        if (len_ < kHeaderLen) return false;
        const size_t total = candidate_total(0);
        if (total == 0) {
            ++stats_.bad_frames;
            drop_front();
            continue;
        }
        if (len_ < total) {
            front_total_ = total;
            return take_inner_packet();
        }
        if (validate_and_take(0, total)) return true;
        drop_front();
    }
    return false;
}

// The candidate at buf_[0] is still incomplete. If a later header in the buffer
// already starts a complete, valid packet, the first candidate was a false header
// (a real packet cannot contain FF FF FD 00: stuffing turns it into FF FF FD FD), so
// deliver that packet now instead of waiting for bytes that may never come.
bool StatusParser::take_inner_packet()
{
    // Bytes before inner_scan_ do not change until something is consumed, so only the
    // new ones are searched for header starts (FF FF FD 00); those found are kept.
    while (inner_scan_ + 3 < len_) {
        const size_t j = inner_scan_;
        if (buf_[j] == 0xFF && buf_[j + 1] == 0xFF && buf_[j + 2] == 0xFD && buf_[j + 3] == 0x00) {
            if (n_inner_ == kMaxInner) break;  // resolve these first, search on later
            inner_[n_inner_++] = static_cast<uint8_t>(j);
        }
        ++inner_scan_;
    }
    for (size_t k = 0; k < n_inner_;) {
        const size_t j = inner_[k];
        if (j + kHeaderLen > len_) { ++k; continue; }
        const size_t total = candidate_total(j);
        if (total != 0 && j + total > len_) { ++k; continue; }  // not complete yet
        if (total != 0 && validate_and_take(j, total)) return true;
        // can never become valid: forget it
        for (size_t m = k + 1; m < n_inner_; ++m) inner_[m - 1] = inner_[m];
        --n_inner_;
    }
    return false;
}

// Checks instruction and CRC over the still-stuffed bytes buf_[at .. at+total), then
// removes the stuffing into pkt_ and consumes everything up to the packet's end
// (bytes before `at` count as skipped). Returns false, consuming nothing, if invalid.
bool StatusParser::validate_and_take(size_t at, size_t total)
{
    const uint8_t *f = buf_ + at;
    const uint16_t want = static_cast<uint16_t>(f[total - 2] | (f[total - 1] << 8));
    if (crc16(0, f, total - 2) != want) {
        ++stats_.crc_errors;
        return false;
    }
    if (f[7] != kStatus) {
        ++stats_.bad_frames;
        return false;
    }
    // De-stuff instruction + error + parameters: drop the second FD of FF FF FD FD
    // (the same test as ROBOTIS's removeStuffing, on the received bytes).
    uint8_t body[kMaxPacket];
    size_t nb = 0;
    for (size_t i = kHeaderLen; i < total - 2; ++i) {
        if (f[i] == 0xFD && i + 1 < total - 2 && f[i + 1] == 0xFD && f[i - 1] == 0xFF && f[i - 2] == 0xFF) continue;
        body[nb++] = f[i];
    }
    // body = 0x55, ERR, params...
    if (nb < 2 || nb - 2 > max_params_) {
        ++stats_.bad_frames;
        return false;
    }
    pkt_.id = f[4];
    pkt_.error = body[1];
    pkt_.n_params = static_cast<uint16_t>(nb - 2);
    std::memcpy(pkt_.params, body + 2, nb - 2);
    ++stats_.packets;
    stats_.bytes_skipped += static_cast<uint32_t>(at);
    const size_t used = at + total;
    std::memmove(buf_, buf_ + used, len_ - used);
    len_ -= used;
    forget_inner();
    return true;
}

}  // namespace ah::dxl
