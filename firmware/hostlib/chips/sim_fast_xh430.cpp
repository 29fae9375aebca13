// sim_fast_xh430.cpp — the register-level model of the XH430-W210-R servo chain on the
// SITL's RS485 bus: each servo's control table (xh430_table.h), Protocol 2.0 framing
// (xh430_wire.h), every instruction, status return levels, return delays and the reply
// order of a chain (XH430 e-manual). Host-only (firmware/hostlib): one chain per
// simulation instance (hal/sim_instance.h), no heap beyond it.
#include "sim_fast_xh430.h"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "../capi/app_api.h"
#include "../capi/sensors_api.h"
#include "../hal/sim_instance.h"
#include "xh430_table.h"
#include "xh430_wire.h"

namespace {
using ah::sim::state;
using namespace ah::sim::xh430;

// ------------------------------------------------------------------ one servo (xh430.XH430)
struct Joint {  // set_joint's values, all checked before any is written
    int32_t position, velocity;
    bool timed;
    uint16_t tick;
};

// false for non-finite truth or time, or a position beyond 32 bits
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
        double r = std::fmod(ms, 32768.0);          // exact; the tick wraps at 32767 (floored)
        if (r < 0.0) r += 32768.0;
        j.tick = uint16_t(r);
    }
    return true;
}

// voltage / temperature the table can hold (16 bits / clamped 8 bits); NaN refused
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

// ------------------------------------------------------------------ the chain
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

// a servo hears the line at its own Baud Rate only: 8N1 UARTs tolerate about 3 %
bool hears(const Servo &s, double line_baud)
{
    const double r = servo_rate(s);
    return r > 0 && std::fabs(r - line_baud) <= 0.03 * (r > line_baud ? r : line_baud);
}

// line_baud == 0: an ideal bus (every servo listens, IDs unique). Otherwise a real line:
// only the servos at that rate hear it (8N1 UARTs tolerate about 3 %), and replies that
// overlap (two servos sharing an ID) are merged as on the wire (wired-AND byte slots).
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

int ah_fast_dxl_transmit_line(const uint8_t *data, size_t n, double baud)
{
    if ((n && !data) || !std::isfinite(baud) || baud <= 0.0) return AH_FAST_DXL_EARG;
    if (n > kMaxInput) return AH_FAST_DXL_ETOOLONG;
    return transmit(data, n, 1e7 / baud, baud);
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
