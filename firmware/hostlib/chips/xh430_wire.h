// xh430_wire.h — the XH430 chain model's constants and its Protocol 2.0 wire: CRC-16,
// byte stuffing, the frame parser and the replies of one transmit (sim_fast_xh430.cpp,
// the only includer). Protocol 2.0 is implemented here from the protocol description
// (CRC-16/UMTS, byte stuffing), independently of firmware/src/dynamixel, so each checks
// the other. Host-only C++.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "sim_fast_xh430.h"

namespace ah::sim::xh430 {


constexpr int kTableSize = AH_FAST_DXL_TABLE_SIZE;
constexpr int kMaxServos = AH_FAST_DXL_MAX_SERVOS;
constexpr size_t kMaxInput = AH_FAST_DXL_MAX_INPUT;
constexpr size_t kMaxLength = 1024;  // FrameParser(max_length=1024)
// what the parser can hold: an unfinished frame (< 7 + kMaxLength bytes) plus one input
constexpr size_t kParserCap = kMaxInput + 7 + kMaxLength;
// Replies of one transmit (static: ~2.4 MiB of .bss). A status packet is at most 7 + 885 (stuffed 0x55, error, 662
// data bytes) + 2 bytes, and needs a READ (14 bytes) or SYNC/BULK_READ frame; CRC-error
// frames need a 4-byte header each: with 4 servos these bounds hold for kMaxInput bytes.
constexpr size_t kMaxReplies = 4 * (kParserCap / 4 + 1);
constexpr size_t kPoolSize = 4 * 900 * (kParserCap / 14 + 1);

constexpr double kPi = 3.141592653589793;  // math.pi
constexpr double kAmpPerUnit = 2.69e-3;
constexpr double kRadPerCount = 2.0 * kPi / 4096.0;
constexpr double kRadSPerUnit = 0.229 * 2.0 * kPi / 60.0;

constexpr uint8_t kBroadcast = 0xFE, kStatus = 0x55, kAlert = 0x80;
enum : uint8_t {
    PING = 0x01, READ = 0x02, WRITE = 0x03, REG_WRITE = 0x04, ACTION = 0x05, FACTORY_RESET = 0x06, REBOOT = 0x08,
    CLEAR = 0x10, SYNC_READ = 0x82, SYNC_WRITE = 0x83, BULK_READ = 0x92, BULK_WRITE = 0x93
};
constexpr uint8_t ERR_RESULT = 1, ERR_INSTRUCTION = 2, ERR_CRC = 3, ERR_RANGE = 4, ERR_LENGTH = 5, ERR_LIMIT = 6,
                  ERR_ACCESS = 7;


// ------------------------------------------------------------------ Protocol 2.0 framing (dxl_packet)
struct CrcTable {
    uint16_t v[256];
    constexpr CrcTable() : v{}
    {
        for (int byte = 0; byte < 256; ++byte) {  // CRC-16/UMTS of each byte value, bitwise, MSB first
            uint32_t crc = uint32_t(byte) << 8;
            for (int b = 0; b < 8; ++b) crc = ((crc & 0x8000u) ? ((crc << 1) ^ 0x8005u) : (crc << 1)) & 0xFFFFu;
            v[byte] = uint16_t(crc);
        }
    }
};
constexpr CrcTable kCrc{};

inline uint16_t crc16(const uint8_t *data, size_t n, uint16_t crc = 0)
{
    for (size_t i = 0; i < n; ++i) crc = uint16_t(((crc << 8) & 0xFF00) ^ kCrc.v[(crc >> 8) ^ data[i]]);
    return crc;
}

inline bool has_ffffd(const uint8_t *p, size_t n)
{
    for (size_t i = 0; i + 2 < n; ++i)
        if (p[i] == 0xFF && p[i + 1] == 0xFF && p[i + 2] == 0xFD) return true;
    return false;
}

// unstuff: drops the 0xFD inserted after FF FF FD (the pattern tested on the output so far)
inline size_t unstuff(const uint8_t *body, size_t n, uint8_t *out)
{
    if (!has_ffffd(body, n)) {
        std::memcpy(out, body, n);
        return n;
    }
    size_t m = 0;
    for (size_t i = 0; i < n; ++i) {
        out[m++] = body[i];
        if (body[i] == 0xFD && m >= 3 && out[m - 2] == 0xFF && out[m - 3] == 0xFF && i + 1 < n && body[i + 1] == 0xFD)
            ++i;  // skip the stuffed copy
    }
    return m;
}

struct Frame {
    uint8_t id, inst;
    bool crc_ok;
    const uint8_t *params;
    size_t nparams;
};

// FrameParser: bytes in, complete frames out; an implausible length drops one byte and
// rescans, a CRC failure is reported and rescanned from the next byte.
class Parser {
public:
    void clear() { len_ = pos_ = 0; }
    void feed(const uint8_t *data, size_t n)
    {
        if (pos_) {
            std::memmove(buf_, buf_ + pos_, len_ - pos_);
            len_ -= pos_;
            pos_ = 0;
        }
        if (n) std::memcpy(buf_ + len_, data, n);  // len_ < 7 + kMaxLength after a drained feed, n <= kMaxInput
        len_ += n;
    }
    bool next(Frame &f)
    {
        for (;;) {
            size_t start = find_header();
            if (start == SIZE_MAX) {
                size_t keep = 0;  // a possible partial header at the end
                for (size_t k = 3; k >= 1; --k)
                    if (len_ - pos_ >= k && std::memcmp(buf_ + len_ - k, kHeader, k) == 0) {
                        keep = k;
                        break;
                    }
                pos_ = len_ - keep;
                return false;
            }
            pos_ = start;
            const uint8_t *b = buf_ + pos_;
            const size_t avail = len_ - pos_;
            if (avail < 7) return false;
            const size_t length = size_t(b[5]) | size_t(b[6]) << 8;
            if (length < 3 || length > kMaxLength) {
                ++pos_;
                continue;
            }
            const size_t total = 7 + length;
            if (avail < total) return false;
            const bool ok = crc16(b, total - 2) == (uint16_t(b[total - 2]) | uint16_t(b[total - 1]) << 8);
            if (!ok) {
                f = Frame{b[4], b[7], false, body_, 0};
                ++pos_;
                return true;
            }
            const size_t m = unstuff(b + 7, total - 9, body_);
            f = Frame{b[4], body_[0], true, body_ + 1, m - 1};
            pos_ += total;
            return true;
        }
    }

private:
    static constexpr uint8_t kHeader[4] = {0xFF, 0xFF, 0xFD, 0x00};
    size_t find_header() const
    {
        for (size_t i = pos_; i + 4 <= len_; ++i)
            if (buf_[i] == 0xFF && buf_[i + 1] == 0xFF && buf_[i + 2] == 0xFD && buf_[i + 3] == 0x00) return i;
        return SIZE_MAX;
    }
    uint8_t buf_[kParserCap] = {};
    uint8_t body_[kMaxLength] = {};
    size_t len_ = 0, pos_ = 0;
};
constexpr uint8_t Parser::kHeader[4];

// ------------------------------------------------------------------ replies of one transmit
struct ReplyDesc {
    size_t off, len;
    double delay_us;
    int order, servo;
    double start_us;
    uint32_t at_us;  // exchange: when it was pushed to start
};

struct Replies {
    uint8_t pool[kPoolSize];
    ReplyDesc desc[kMaxReplies];
    ReplyDesc scratch[kMaxReplies];
    size_t used = 0, count = 0;
    bool overflow = false;

    void clear() { used = count = 0, overflow = false; }
    // status_packet(id, error, data): header, id, stuffed length, stuffed 0x55 + error + data, CRC
    void add(uint8_t id, uint8_t error, const uint8_t *data, size_t n, double delay_us, int order, int servo)
    {
        const size_t worst = 7 + (2 + n) * 2 + 2;
        if (count >= kMaxReplies || used + worst > kPoolSize) {
            overflow = true;
            return;
        }
        uint8_t *p = pool + used;
        const size_t nl = n + 4;  // unstuffed length field: inst + error + data + CRC
        size_t m = 7;
        // stuff(body, before=length bytes): 0xFD added after every FF FF FD of the original sequence
        uint8_t s2 = uint8_t(nl & 0xFF), s1 = uint8_t(nl >> 8);
        for (size_t i = 0; i < n + 2; ++i) {
            const uint8_t b = i == 0 ? kStatus : i == 1 ? error : data[i - 2];
            p[m++] = b;
            if (b == 0xFD && s1 == 0xFF && s2 == 0xFF) p[m++] = 0xFD;
            s2 = s1;
            s1 = b;
        }
        const size_t length = m - 7 + 2;
        p[0] = 0xFF, p[1] = 0xFF, p[2] = 0xFD, p[3] = 0x00, p[4] = id;
        p[5] = uint8_t(length & 0xFF), p[6] = uint8_t(length >> 8);
        const uint16_t crc = crc16(p, m);
        p[m++] = uint8_t(crc & 0xFF);
        p[m++] = uint8_t(crc >> 8);
        desc[count++] = ReplyDesc{used, m, delay_us, order, servo, 0.0, 0};
        used += m;
    }
    // replies.sort(key=order) over the servo-major list: here generated frame-major, so the
    // stable key is (order, servo); bottom-up merge sort (stable), skipped when in order
    void sort()
    {
        bool sorted = true;
        for (size_t i = 1; i < count && sorted; ++i) sorted = !less(desc[i], desc[i - 1]);
        if (sorted) return;
        ReplyDesc *a = desc, *b = scratch;
        for (size_t w = 1; w < count; w *= 2) {
            for (size_t lo = 0; lo < count; lo += 2 * w) {
                const size_t mid = lo + w < count ? lo + w : count, hi = lo + 2 * w < count ? lo + 2 * w : count;
                size_t i = lo, j = mid, k = lo;
                while (i < mid && j < hi) b[k++] = less(a[j], a[i]) ? a[j++] : a[i++];
                while (i < mid) b[k++] = a[i++];
                while (j < hi) b[k++] = a[j++];
            }
            ReplyDesc *t = a;
            a = b;
            b = t;
        }
        if (a != desc) std::memcpy(desc, a, count * sizeof(ReplyDesc));
    }
    // each reply starts its return delay after the previous one ended
    void schedule(double byte_time_us)
    {
        double t = 0.0;
        for (size_t i = 0; i < count; ++i) {
            const double start = t + desc[i].delay_us;
            desc[i].start_us = start;
            t = start + double(desc[i].len) * byte_time_us;
        }
    }

    // on a real line: replies of one order (a unicast instruction to an ID that two
    // servos share) all start their own return delay after the previous order's end
    void schedule_line(double byte_time_us)
    {
        double t = 0.0;
        for (size_t i = 0; i < count;) {
            double end = t;
            size_t j = i;
            for (; j < count && desc[j].order == desc[i].order; ++j) {
                const double start = t + desc[j].delay_us;
                desc[j].start_us = start;
                const double e = start + double(desc[j].len) * byte_time_us;
                if (e > end) end = e;
            }
            t = end;
            i = j;
        }
    }
    // overlapping replies merged: a cluster of them becomes one transmission from its
    // first start, byte slots ANDed (replies that overlap nobody are left alone)
    void merge_overlaps(double byte_time_us)
    {
        if (count < 2) return;
        size_t idx[kMaxReplies];
        for (size_t k = 0; k < count; ++k) idx[k] = k;
        for (size_t k = 1; k < count; ++k)  // stable insertion sort by start
            for (size_t m = k; m > 0 && desc[idx[m]].start_us < desc[idx[m - 1]].start_us; --m) {
                const size_t tmp = idx[m];
                idx[m] = idx[m - 1];
                idx[m - 1] = tmp;
            }
        size_t n_out = 0;
        for (size_t i = 0; i < count;) {
            const ReplyDesc &first = desc[idx[i]];
            double end = first.start_us + double(first.len) * byte_time_us;
            size_t j = i + 1;
            for (; j < count && desc[idx[j]].start_us < end; ++j) {
                const double e = desc[idx[j]].start_us + double(desc[idx[j]].len) * byte_time_us;
                if (e > end) end = e;
            }
            ReplyDesc out = first;
            if (j > i + 1) {
                size_t total = 0;
                for (size_t k = i; k < j; ++k) {
                    const ReplyDesc &d = desc[idx[k]];
                    const size_t at = size_t(std::nearbyint((d.start_us - first.start_us) / byte_time_us)) + d.len;
                    if (at > total) total = at;
                }
                if (used + total > kPoolSize) {
                    overflow = true;
                    return;
                }
                uint8_t *p = pool + used;
                std::memset(p, 0xFF, total);
                for (size_t k = i; k < j; ++k) {
                    const ReplyDesc &d = desc[idx[k]];
                    const size_t at = size_t(std::nearbyint((d.start_us - first.start_us) / byte_time_us));
                    for (size_t m = 0; m < d.len; ++m) p[at + m] &= pool[d.off + m];
                }
                out.off = used;
                out.len = total;
                used += total;
            }
            scratch[n_out++] = out;
            i = j;
        }
        std::memcpy(desc, scratch, n_out * sizeof(ReplyDesc));
        count = n_out;
    }

private:
    static bool less(const ReplyDesc &x, const ReplyDesc &y)
    {
        return x.order < y.order || (x.order == y.order && x.servo < y.servo);
    }
};


}  // namespace ah::sim::xh430
