// sim_fast_xh430.cpp — C++ fast path of the XH430-W210-R servo chain on the SITL's RS485
// bus (issue 7 benchmark): the Python simulators host/aerohook/sim/devices/xh430.py
// (XH430, Rs485Bus) and dxl_packet.py (CRC, stuffing, FrameParser) stay THE reference;
// every rule below is theirs, in the same order, and tests/test_sitl_fast_xh430.py
// compares every reply byte, start delay, control table and current command.
// Protocol 2.0 is re-implemented here from the protocol description (CRC-16/UMTS,
// byte stuffing), independently of firmware/src/dynamixel, so each checks the other.
// Host-only (firmware/hostlib): one process-wide chain in static storage, no heap.
#include "sim_fast_xh430.h"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "../capi/app_api.h"
#include "../capi/sensors_api.h"
#include "../hal/sim_instance.h"

namespace {
using ah::sim::state;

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

// ------------------------------------------------------------------ control table (xh430._items)
struct Item {
    int addr, size;
    bool writable, eeprom;
    int64_t def, lo, hi;
    bool is_signed;
};
constexpr bool E = true, R = false;
constexpr int64_t kBig = 2147483647LL;
constexpr Item kItems[] = {
    {0, 2, false, E, 1010, 0, 65535, false},            // model_number
    {2, 4, false, E, 0, 0, 4294967295LL, false},         // model_information
    {6, 1, false, E, 48, 0, 255, false},                 // firmware_version
    {7, 1, true, E, 1, 0, 252, false},                   // id
    {8, 1, true, E, 1, 0, 7, false},                     // baud_rate
    {9, 1, true, E, 250, 0, 254, false},                 // return_delay_time
    {10, 1, true, E, 0, 0, 13, false},                   // drive_mode
    {11, 1, true, E, 3, 0, 16, false},                   // operating_mode
    {12, 1, true, E, 255, 0, 255, false},                // secondary_id
    {13, 1, true, E, 2, 1, 2, false},                    // protocol_type
    {20, 4, true, E, 0, -1044479, 1044479, true},        // homing_offset
    {24, 4, true, E, 10, 0, 1023, false},                // moving_threshold
    {31, 1, true, E, 80, 0, 100, false},                 // temperature_limit
    {32, 2, true, E, 160, 95, 160, false},               // max_voltage_limit
    {34, 2, true, E, 95, 95, 160, false},                // min_voltage_limit
    {36, 2, true, E, 885, 0, 885, false},                // pwm_limit
    {38, 2, true, E, 648, 0, 648, false},                // current_limit
    {40, 4, true, E, 32767, 0, 32767, false},            // acceleration_limit
    {44, 4, true, E, 360, 0, 1023, false},               // velocity_limit
    {48, 4, true, E, 4095, 0, 4095, false},              // max_position_limit
    {52, 4, true, E, 0, 0, 4095, false},                 // min_position_limit
    {63, 1, true, E, 52, 0, 255, false},                 // shutdown
    {64, 1, true, R, 0, 0, 1, false},                    // torque_enable
    {65, 1, true, R, 0, 0, 1, false},                    // led
    {68, 1, true, R, 2, 0, 2, false},                    // status_return_level
    {69, 1, false, R, 0, 0, 1, false},                   // registered_instruction
    {70, 1, false, R, 0, 0, 255, false},                 // hardware_error_status
    {76, 2, true, R, 1920, 0, 16383, false},             // velocity_i_gain
    {78, 2, true, R, 100, 0, 16383, false},              // velocity_p_gain
    {80, 2, true, R, 0, 0, 16383, false},                // position_d_gain
    {82, 2, true, R, 0, 0, 16383, false},                // position_i_gain
    {84, 2, true, R, 900, 0, 16383, false},              // position_p_gain
    {88, 2, true, R, 0, 0, 16383, false},                // feedforward_2nd_gain
    {90, 2, true, R, 0, 0, 16383, false},                // feedforward_1st_gain
    {98, 1, true, R, 0, 0, 127, false},                  // bus_watchdog
    {100, 2, true, R, 0, -885, 885, true},               // goal_pwm
    {102, 2, true, R, 0, -32768, 32767, true},           // goal_current (within +-Current Limit, checked apart)
    {104, 4, true, R, 0, -360, 360, true},               // goal_velocity
    {108, 4, true, R, 0, 0, 32767, false},               // profile_acceleration
    {112, 4, true, R, 0, 0, 32767, false},               // profile_velocity
    {116, 4, true, R, 0, 0, 4095, false},                // goal_position
    {120, 2, false, R, 0, 0, 32767, false},              // realtime_tick
    {122, 1, false, R, 0, 0, 1, false},                  // moving
    {123, 1, false, R, 0, 0, 255, false},                // moving_status
    {124, 2, false, R, 0, -885, 885, true},              // present_pwm
    {126, 2, false, R, 0, -32768, 32767, true},          // present_current
    {128, 4, false, R, 0, -kBig - 1, kBig, true},        // present_velocity
    {132, 4, false, R, 0, -kBig - 1, kBig, true},        // present_position
    {136, 4, false, R, 0, -kBig - 1, kBig, true},        // velocity_trajectory
    {140, 4, false, R, 0, -kBig - 1, kBig, true},        // position_trajectory
    {144, 2, false, R, 120, 0, 65535, false},            // present_input_voltage
    {146, 1, false, R, 30, 0, 255, false},               // present_temperature
};
constexpr int kItemCount = int(sizeof kItems / sizeof kItems[0]);
constexpr int kId = 7, kBaud = 8, kReturnDelay = 9, kOperatingMode = 11, kTorque = 64, kStatusLevel = 68,
              kRegistered = 69, kHwError = 70, kCurrentLimit = 38, kGoalCurrent = 102, kTick = 120,
              kPresentCurrent = 126, kPresentVelocity = 128, kPresentPosition = 132, kVoltage = 144,
              kTemperature = 146;
constexpr int kGoalCurrentItem = 36, kTorqueItem = 22;  // indices into kItems

// which item owns each table byte (-1: none); the indirect blocks are plain RAM bytes
struct OwnerMap {
    int8_t idx[kTableSize];
    constexpr OwnerMap() : idx{}
    {
        for (int a = 0; a < kTableSize; ++a) idx[a] = -1;
        for (int k = 0; k < kItemCount; ++k)
            for (int a = kItems[k].addr; a < kItems[k].addr + kItems[k].size; ++a) idx[a] = int8_t(k);
    }
};
constexpr OwnerMap kOwner{};
static_assert(kItems[kGoalCurrentItem].addr == kGoalCurrent && kItems[kTorqueItem].addr == kTorque,
              "item indices out of step with the table");

bool indirect(int a) { return (a >= 168 && a < 252) || (a >= 578 && a < 662); }

int64_t decode(const uint8_t *p, int size, bool is_signed)
{
    uint64_t u = 0;
    for (int i = 0; i < size; ++i) u |= uint64_t(p[i]) << (8 * i);
    if (is_signed && (u >> (8 * size - 1)) & 1u) return int64_t(u) - (int64_t(1) << (8 * size));
    return int64_t(u);
}
void put_le(uint8_t *t, int addr, int size, int64_t v)
{
    const uint64_t u = uint64_t(v);
    for (int i = 0; i < size; ++i) t[addr + i] = uint8_t(u >> (8 * i));
}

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

uint16_t crc16(const uint8_t *data, size_t n, uint16_t crc = 0)
{
    for (size_t i = 0; i < n; ++i) crc = uint16_t(((crc << 8) & 0xFF00) ^ kCrc.v[(crc >> 8) ^ data[i]]);
    return crc;
}

bool has_ffffd(const uint8_t *p, size_t n)
{
    for (size_t i = 0; i + 2 < n; ++i)
        if (p[i] == 0xFF && p[i + 1] == 0xFF && p[i + 2] == 0xFD) return true;
    return false;
}

// unstuff: drops the 0xFD inserted after FF FF FD (the pattern tested on the output so far)
size_t unstuff(const uint8_t *body, size_t n, uint8_t *out)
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

    // xh430_line.Xh430Line: replies of one order (a unicast instruction to an ID that two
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
    // xh430_line._merge: a cluster of overlapping replies becomes one transmission from its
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

// ------------------------------------------------------------------ one servo (xh430.XH430)
struct Joint {  // set_joint's values, all checked before any is written
    int32_t position, velocity;
    bool timed;
    uint16_t tick;
};

// false where the reference raises (non-finite truth or time, a position beyond 32 bits)
bool prepare_joint(double theta, double theta_dot, bool timed, double time_s, int32_t zero_counts, Joint &j)
{
    if (!(std::isfinite(theta) && std::isfinite(theta_dot))) return false;
    const double vq = std::nearbyint(theta_dot / kRadSPerUnit);  // round(): half to even
    const double pq = std::nearbyint(theta / kRadPerCount);
    if (!std::isfinite(vq) || !std::isfinite(pq)) return false;  // round(inf) raises OverflowError
    j.velocity = vq < -2147483648.0 ? INT32_MIN : vq > 2147483647.0 ? INT32_MAX : int32_t(vq);
    const double pos = double(zero_counts) + pq;  // exact: both integral, |pq| < 2^53 checked below
    if (!(pq > -4.0e9 && pq < 4.0e9) || pos < -2147483648.0 || pos > 2147483647.0) return false;
    j.position = int32_t(int64_t(zero_counts) + int64_t(pq));
    j.timed = timed;
    j.tick = 0;
    if (timed) {
        if (!std::isfinite(time_s)) return false;  // int(nan) / int(inf) raise
        double ms = std::trunc(time_s * 1000.0);    // int(): towards zero
        double r = std::fmod(ms, 32768.0);          // exact; Python's % is floored
        if (r < 0.0) r += 32768.0;
        j.tick = uint16_t(r);
    }
    return true;
}

// voltage / temperature the reference can pack (H / clamped B); round(nan) raises
bool supply_ok(double voltage, double temperature)
{
    return std::isfinite(voltage) && std::isfinite(temperature) && std::nearbyint(voltage * 10.0) <= 65535.0;
}

class Servo {
public:
    uint8_t t[kTableSize] = {};
    int32_t zero_counts = 2048;
    double k_m = 1.402, iota = -0.05, voltage = 12.0, temperature = 30.0;
    int64_t instructions = 0, crc_errors = 0;

    void power_on(uint8_t id, int32_t zc, double km, double io, double v, double temp)
    {
        zero_counts = zc, k_m = km, iota = io;
        factory(false, false);
        t[kId] = id;
        has_reg = false;
        voltage = v, temperature = temp;
        instructions = crc_errors = 0;
        Joint j{};
        prepare_joint(0.0, 0.0, false, 0.0, zero_counts, j);
        apply_joint(j);
    }
    void apply_joint(const Joint &j)
    {
        put_le(t, kPresentCurrent, 2, drive_units());
        put_le(t, kPresentVelocity, 4, j.velocity);
        put_le(t, kPresentPosition, 4, j.position);
        const double vq = std::nearbyint(voltage * 10.0), tq = std::nearbyint(temperature);
        put_le(t, kVoltage, 2, vq < 0.0 ? 0 : int64_t(vq));
        put_le(t, kTemperature, 1, tq < 0.0 ? 0 : tq > 255.0 ? 255 : int64_t(tq));
        if (j.timed) put_le(t, kTick, 2, j.tick);
    }
    // Goal Current units the current loop produces (0 with torque off, not in current
    // control mode, or after a hardware error)
    int64_t drive_units() const
    {
        if (t[kTorque] != 1 || t[kOperatingMode] != 0 || t[kHwError]) return 0;
        const int64_t lim = int64_t(t[kCurrentLimit]) | int64_t(t[kCurrentLimit + 1]) << 8;
        const int64_t goal = decode(t + kGoalCurrent, 2, true);
        return goal < -lim ? -lim : goal > lim ? lim : goal;
    }
    double current_command() const { return double(drive_units()) * kAmpPerUnit; }
    double torque() const
    {
        const double i = current_command();
        const double mag = k_m * std::fabs(i) + iota;  // eqs 4.4, 4.5
        return (i != 0.0 && mag > 0.0) ? std::copysign(mag, i) : 0.0;
    }
    void inject_hardware_error(int64_t bits)
    {
        t[kHwError] = uint8_t(bits & 0xFF);
        if (bits) t[kTorque] = 0;
    }
    void handle(const Frame &f, Replies &out, int me_index);

private:
    bool has_reg = false;
    int reg_addr = 0;
    size_t reg_len = 0;
    uint8_t reg_data[kTableSize] = {};

    bool torque_enabled() const { return t[kTorque] == 1; }
    double return_delay_us() const { return 2.0 * t[kReturnDelay]; }
    uint8_t error_byte(uint8_t number) const { return uint8_t(number | (t[kHwError] ? kAlert : 0)); }
    void status(Replies &out, int me_index, uint8_t err, const uint8_t *data = nullptr, size_t n = 0, int order = 0)
    {
        out.add(t[kId], error_byte(err), data, n, return_delay_us(), order, me_index);
    }
    bool may_reply(uint8_t inst) const
    {
        const uint8_t level = t[kStatusLevel];
        return inst == PING || level == 2 || (level == 1 && (inst == READ || inst == SYNC_READ || inst == BULK_READ));
    }
    void factory(bool keep_id, bool keep_baud)
    {
        const uint8_t id = keep_id ? t[kId] : 1, baud = keep_baud ? t[kBaud] : 1;
        std::memset(t, 0, sizeof t);
        for (const Item &it : kItems) put_le(t, it.addr, it.size, it.def);
        t[kId] = id;
        t[kBaud] = baud;
    }
    void reboot()
    {
        for (const Item &it : kItems)  // RAM items to defaults; EEPROM (0..63) as it was
            if (!it.eeprom) put_le(t, it.addr, it.size, it.def);
        has_reg = false;
        Joint j{};
        prepare_joint(0.0, 0.0, false, 0.0, zero_counts, j);
        apply_joint(j);
    }
    // _read: the error number; the current loop runs continuously, so Present Current first
    uint8_t read(int addr, int length)
    {
        if (length <= 0 || addr < 0 || addr + length > kTableSize) return ERR_ACCESS;
        put_le(t, kPresentCurrent, 2, drive_units());
        return 0;
    }
    // _write: the servo's rules; the error number (0 = ok)
    uint8_t write(int addr, const uint8_t *data, size_t n, bool check_only = false)
    {
        const int end = addr + int(n);
        if (!n || addr < 0 || n > size_t(kTableSize) || end > kTableSize) return ERR_ACCESS;
        int touched[kItemCount];
        int nt = 0;
        for (int a = addr; a < end;) {
            if (indirect(a)) {
                ++a;
                continue;
            }
            const int k = kOwner.idx[a];
            if (k < 0 || !kItems[k].writable) return ERR_ACCESS;
            const Item &it = kItems[k];
            if (it.addr < addr || it.addr + it.size > end) return ERR_LENGTH;  // an item is written whole
            if (it.eeprom && torque_enabled()) return ERR_ACCESS;              // EEPROM locked while torque on
            touched[nt++] = k;
            a = it.addr + it.size;
        }
        bool has_goal = false, has_torque = false;
        int64_t goal = 0, torque_value = 0;
        for (int i = 0; i < nt; ++i) {
            const Item &it = kItems[touched[i]];
            const int64_t v = decode(data + (it.addr - addr), it.size, it.is_signed);
            if (!(it.lo <= v && v <= it.hi)) return ERR_RANGE;
            if (touched[i] == kGoalCurrentItem) has_goal = true, goal = v;
            if (touched[i] == kTorqueItem) has_torque = true, torque_value = v;
        }
        const int64_t lim = int64_t(t[kCurrentLimit]) | int64_t(t[kCurrentLimit + 1]) << 8;
        if (has_goal && (goal < 0 ? -goal : goal) > lim) return ERR_LIMIT;
        if (has_torque && torque_value == 1 && t[kHwError]) return ERR_RESULT;  // only REBOOT re-enables torque
        if (check_only) return 0;
        std::memcpy(t + addr, data, n);
        return 0;
    }
    void handle_group(const Frame &f, Replies &out, int me_index);
};

void Servo::handle(const Frame &f, Replies &out, int me_index)
{
    const uint8_t me = t[kId];
    if (!f.crc_ok) {
        if (f.id == me) {
            ++crc_errors;
            if (may_reply(READ)) status(out, me_index, ERR_CRC);
        }
        return;
    }
    const uint8_t *p = f.params;
    const size_t np = f.nparams;
    if (f.inst == SYNC_READ || f.inst == SYNC_WRITE || f.inst == BULK_READ || f.inst == BULK_WRITE) {
        if (f.id == kBroadcast) handle_group(f, out, me_index);
        return;
    }
    if (f.id != me && f.id != kBroadcast) return;
    ++instructions;
    const bool broadcast = f.id == kBroadcast;
    const bool replies = may_reply(f.inst);  // decided on receipt: a write to 68 answers at the old level
    uint8_t err = 0;
    const uint8_t *data = nullptr;
    size_t nd = 0;
    uint8_t ping[3];
    switch (f.inst) {
    case PING:
        ping[0] = t[0], ping[1] = t[1], ping[2] = t[6];
        data = ping, nd = 3;
        if (broadcast) {  // every servo answers, spaced by ID so they do not collide
            out.add(me, error_byte(0), ping, 3, return_delay_us(), me, me_index);
            return;
        }
        break;
    case READ:
        if (np != 4) {
            err = ERR_LENGTH;
        } else {
            const int addr = p[0] | p[1] << 8, len = p[2] | p[3] << 8;
            err = read(addr, len);
            if (!err) data = t + addr, nd = size_t(len);
        }
        break;
    case WRITE:
        err = np < 3 ? ERR_LENGTH : write(p[0] | p[1] << 8, p + 2, np - 2);
        break;
    case REG_WRITE:
        err = np < 3 ? ERR_LENGTH : write(p[0] | p[1] << 8, p + 2, np - 2, true);
        if (!err) {
            has_reg = true;
            reg_addr = p[0] | p[1] << 8;
            reg_len = np - 2;  // <= the table size: the check passed
            std::memcpy(reg_data, p + 2, reg_len);
            t[kRegistered] = 1;
        }
        break;
    case ACTION:
        if (has_reg) {
            err = write(reg_addr, reg_data, reg_len);
            has_reg = false;
            t[kRegistered] = 0;
        }
        break;
    case REBOOT:
        if (!broadcast) status(out, me_index, 0);  // answered whatever the return level
        reboot();
        return;
    case FACTORY_RESET: {
        const uint8_t opt = np ? p[0] : 0xFF;
        if (torque_enabled()) {
            err = ERR_ACCESS;
        } else {
            if (!broadcast) status(out, me_index, 0);
            factory(opt == 0x01 || opt == 0x02, opt == 0x02);
            return;
        }
        break;
    }
    case CLEAR: {
        static constexpr uint8_t kKey[5] = {0x01, 0x44, 0x58, 0x4C, 0x22};
        err = (np >= 5 && std::memcmp(p, kKey, 5) == 0) ? 0 : ERR_RANGE;
        break;
    }
    default:
        err = ERR_INSTRUCTION;
    }
    if (broadcast || !replies) return;
    if (err) data = nullptr, nd = 0;
    status(out, me_index, err, data, nd);
}

void Servo::handle_group(const Frame &f, Replies &out, int me_index)
{
    const uint8_t me = t[kId];
    const uint8_t *p = f.params;
    const size_t np = f.nparams;
    if (f.inst == SYNC_READ || f.inst == SYNC_WRITE) {
        if (np < 4) return;
        const int addr = p[0] | p[1] << 8, length = p[2] | p[3] << 8;
        if (f.inst == SYNC_READ) {
            size_t idx = 0;
            while (4 + idx < np && p[4 + idx] != me) ++idx;
            if (4 + idx >= np) return;
            ++instructions;
            const uint8_t err = read(addr, length);
            if (may_reply(f.inst))
                status(out, me_index, err, err ? nullptr : t + addr, err ? 0 : size_t(length), int(idx));
            return;
        }
        const uint8_t *blocks = p + 4;
        const long nb = long(np) - 4;
        for (long k = 0; k < nb - length; k += length + 1)  // range(0, len(blocks) - length, length + 1)
            if (blocks[k] == me) {
                ++instructions;
                write(addr, blocks + k + 1, size_t(length));  // no status: errors are silent
            }
        return;
    }
    if (f.inst == BULK_READ) {
        int order = 0;
        for (size_t k = 0; k + 4 < np; k += 5, ++order)
            if (p[k] == me) {
                ++instructions;
                const int addr = p[k + 1] | p[k + 2] << 8, length = p[k + 3] | p[k + 4] << 8;
                const uint8_t err = read(addr, length);
                if (may_reply(f.inst))
                    status(out, me_index, err, err ? nullptr : t + addr, err ? 0 : size_t(length), order);
                return;
            }
        return;
    }
    size_t k = 0;
    while (k + 5 <= np) {  // BULK_WRITE: {id, addr(2), len(2), data}; the last block may be cut short
        const size_t length = size_t(p[k + 3]) | size_t(p[k + 4]) << 8;
        if (p[k] == me) {
            ++instructions;
            const size_t avail = np - (k + 5);
            write(p[k + 1] | p[k + 2] << 8, p + k + 5, length < avail ? length : avail);
        }
        k += 5 + length;
    }
}

// ------------------------------------------------------------------ the chain (xh430.Rs485Bus)
struct Chain {
    Servo servo[kMaxServos];
    int n = 0;
    Parser parser;  // every servo sees the same bytes from power-on: one parser frames for all
    Replies replies;
    uint8_t wire[kMaxInput];
    size_t wire_n = 0;  // bytes the last exchange took off the wire (kept for the tests)
};
Chain &chain() { return state<Chain>(); }  // the chain of the selected board (sim_instance.h)

bool bad_index(int k) { return k < 0 || k >= chain().n; }

// The rate a servo's UART runs at (Baud Rate register, XH430 e-manual), 0 for a bad code.
double servo_rate(const Servo &s)
{
    static const double kRate[8] = {9600, 57600, 115200, 1e6, 2e6, 3e6, 4e6, 4.5e6};
    return s.t[kBaud] < 8 ? kRate[s.t[kBaud]] : 0.0;
}

// xh430_line.rates_match: 8N1 UARTs tolerate about 3 %
bool hears(const Servo &s, double line_baud)
{
    const double r = servo_rate(s);
    return r > 0 && std::fabs(r - line_baud) <= 0.03 * (r > line_baud ? r : line_baud);
}

// line_baud == 0: xh430.Rs485Bus (every servo listens, IDs unique). Otherwise
// xh430_line.Xh430Line: only the servos at that rate hear it, and replies that overlap
// (two servos sharing an ID) are merged as on the wire.
int transmit(const uint8_t *data, size_t n, double byte_time_us, double line_baud = 0.0)
{
    Chain &c = chain();
    c.replies.clear();
    c.parser.feed(data, n);
    Frame f{};
    while (c.parser.next(f))
        for (int s = 0; s < c.n; ++s)
            if (line_baud == 0.0 || hears(c.servo[s], line_baud)) c.servo[s].handle(f, c.replies, s);
    if (c.replies.overflow) return AH_FAST_DXL_EOVERFLOW;  // not reached within the bounds above
    c.replies.sort();
    if (line_baud == 0.0) {
        c.replies.schedule(byte_time_us);
    } else {
        c.replies.schedule_line(byte_time_us);
        c.replies.merge_overlaps(byte_time_us);
        if (c.replies.overflow) return AH_FAST_DXL_EOVERFLOW;
    }
    return int(c.replies.count);
}

// Sitl._exchange_dxl for the whole chain; truth checked before anything moves
int exchange(const double *theta, const double *theta_dot, double time_s)
{
    Chain &c = chain();
    Joint j[kMaxServos];
    for (int s = 0; s < c.n; ++s)
        if (!prepare_joint(theta[s], theta_dot[s], true, time_s, c.servo[s].zero_counts, j[s])) return AH_FAST_DXL_EARG;
    const uint32_t baud = ah_app_dxl_baud();
    if (!baud) return AH_FAST_DXL_ENOBAUD;  // nothing taken off the wire
    const size_t n = ah_app_dxl_take_wire(c.wire, kMaxInput);
    c.wire_n = n;
    if (!n) {
        c.replies.clear();  // nothing sent, nothing answered
        return 0;
    }
    for (int s = 0; s < c.n; ++s) c.servo[s].apply_joint(j[s]);
    const int count = transmit(c.wire, n, 1e7 / double(baud), double(baud));
    if (count < 0) return count;
    const uint32_t now = ah_sim_time_us();
    size_t pushed = 0;
    for (int i = 0; i < count; ++i) {
        ReplyDesc &d = c.replies.desc[i];
        d.at_us = uint32_t((uint64_t(now) + uint64_t(int64_t(d.start_us))) & 0xFFFFFFFFu);  // (now + int(start))
        pushed += ah_app_dxl_push_rx(c.replies.pool + d.off, d.len, d.at_us);
    }
    return int(pushed);
}

}  // namespace

extern "C" {

int ah_fast_dxl_reset(int n, const uint8_t ids[], const int32_t zero_counts[], const double k_m[],
                      const double iota[], double voltage, double temperature)
{
    if (n < 1 || n > kMaxServos || !ids || !zero_counts || !k_m || !iota || !supply_ok(voltage, temperature))
        return AH_FAST_DXL_EARG;
    for (int k = 0; k < n; ++k) {
        Joint j{};
        if (ids[k] > 252 || !std::isfinite(k_m[k]) || !std::isfinite(iota[k]) ||
            !prepare_joint(0.0, 0.0, false, 0.0, zero_counts[k], j))
            return AH_FAST_DXL_EARG;
    }
    Chain &c = chain();
    c.n = n;
    c.parser.clear();
    c.replies.clear();
    c.wire_n = 0;
    for (int k = 0; k < n; ++k) c.servo[k].power_on(ids[k], zero_counts[k], k_m[k], iota[k], voltage, temperature);
    return 0;
}

int ah_fast_dxl_count(void) { return chain().n; }

int ah_fast_dxl_set_joint(int k, double theta, double theta_dot, double time_s)
{
    Joint j{};
    if (bad_index(k) || !prepare_joint(theta, theta_dot, true, time_s, chain().servo[k].zero_counts, j))
        return AH_FAST_DXL_EARG;
    chain().servo[k].apply_joint(j);
    return 0;
}

int ah_fast_dxl_set_joint_untimed(int k, double theta, double theta_dot)
{
    Joint j{};
    if (bad_index(k) || !prepare_joint(theta, theta_dot, false, 0.0, chain().servo[k].zero_counts, j))
        return AH_FAST_DXL_EARG;
    chain().servo[k].apply_joint(j);
    return 0;
}

int ah_fast_dxl_set_supply(int k, double voltage, double temperature)
{
    if (bad_index(k) || !supply_ok(voltage, temperature)) return AH_FAST_DXL_EARG;
    chain().servo[k].voltage = voltage;
    chain().servo[k].temperature = temperature;
    return 0;
}

int ah_fast_dxl_transmit(const uint8_t *data, size_t n, double byte_time_us)
{
    if ((n && !data) || !std::isfinite(byte_time_us) || byte_time_us < 0.0) return AH_FAST_DXL_EARG;
    if (n > kMaxInput) return AH_FAST_DXL_ETOOLONG;
    return transmit(data, n, byte_time_us);
}

int ah_fast_dxl_reply(int i, uint8_t *out, size_t cap, double *start_us)
{
    const Replies &r = chain().replies;
    if (i < 0 || size_t(i) >= r.count || !out || cap < r.desc[i].len) return AH_FAST_DXL_EARG;
    std::memcpy(out, r.pool + r.desc[i].off, r.desc[i].len);
    if (start_us) *start_us = r.desc[i].start_us;
    return int(r.desc[i].len);
}

uint32_t ah_fast_dxl_reply_at(int i)
{
    const Replies &r = chain().replies;
    return i >= 0 && size_t(i) < r.count ? r.desc[i].at_us : 0;
}

size_t ah_fast_dxl_last_wire(uint8_t *out, size_t cap)
{
    const size_t n = chain().wire_n < cap ? chain().wire_n : cap;
    if (out && n) std::memcpy(out, chain().wire, n);
    return out ? n : 0;
}

int ah_fast_dxl_exchange(const double theta[], const double theta_dot[], double time_s)
{
    if (!theta || !theta_dot) return AH_FAST_DXL_EARG;
    return exchange(theta, theta_dot, time_s);
}

int ah_fast_dxl_exchange2(double theta0, double theta1, double theta_dot0, double theta_dot1, double time_s)
{
    if (chain().n != 2) return AH_FAST_DXL_EARG;
    const double th[2] = {theta0, theta1}, thd[2] = {theta_dot0, theta_dot1};
    return exchange(th, thd, time_s);
}

double ah_fast_dxl_current(int k) { return bad_index(k) ? NAN : chain().servo[k].current_command(); }
double ah_fast_dxl_torque(int k) { return bad_index(k) ? NAN : chain().servo[k].torque(); }

int ah_fast_dxl_table(int k, uint8_t *out)
{
    if (bad_index(k) || !out) return AH_FAST_DXL_EARG;
    std::memcpy(out, chain().servo[k].t, kTableSize);
    return kTableSize;
}

int ah_fast_dxl_poke(int k, size_t addr, const uint8_t *data, size_t n)
{
    if (bad_index(k) || (n && !data) || addr > size_t(kTableSize) || n > size_t(kTableSize) - addr)
        return AH_FAST_DXL_EARG;
    if (n) std::memcpy(chain().servo[k].t + addr, data, n);
    return 0;
}

int ah_fast_dxl_inject_hardware_error(int k, int64_t bits)
{
    if (bad_index(k)) return AH_FAST_DXL_EARG;
    chain().servo[k].inject_hardware_error(bits);
    return 0;
}

int64_t ah_fast_dxl_counter(int k, int which)
{
    if (bad_index(k)) return AH_FAST_DXL_EARG;
    if (which == AH_FAST_DXL_COUNT_INSTRUCTIONS) return chain().servo[k].instructions;
    if (which == AH_FAST_DXL_COUNT_CRC_ERRORS) return chain().servo[k].crc_errors;
    return AH_FAST_DXL_EARG;
}

}  // extern "C"
