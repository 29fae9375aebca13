// sim_fast_baro.cpp — C++ register models of the two barometers, answering the sim I2C bus
// directly so that the lockstep SITL pays no Python callback per transfer: the BMP388 (BMP388
// datasheet 4-5 registers; Bosch BMP3 API float compensation, inverted to turn the truth into
// ADC codes) and the BMP180 (its model in sim_fast_bmp180.h). Where the compensation cannot be
// inverted (a division by zero, an overflow) the chip refuses the transfer (NAK).
// tests/firmware/hostlib/test_chip_baro_datasheet.py holds them to the datasheets' worked
// examples. Host-only (firmware/hostlib): one of each per simulation instance, no heap.
// The host build has no FMA (-O2, x86-64 baseline), so a * b + c rounds twice.
#include "sim_fast_baro.h"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <initializer_list>

#include "py_float.h"
#include "sim_fast_bmp180.h"
#include "sim_fast_common.h"
#include "../hal/sim_hal.h"
#include "../hal/sim_instance.h"

namespace ah::sim {
namespace {
using namespace pyfloat;

using fast::kOff;
using fast::RegisterDevice;
using baro_model::BaroTruth;
using baro_model::Bmp180;

// ------------------------------------------------------------------ BMP388
constexpr uint8_t kBmp388Nvm[21] = {0x23, 0x6B, 0x58, 0x49, 0xF6, 0x5C, 0xFF, 0xCE, 0xF4, 0x23, 0x00,
                                    0xEA, 0x63, 0x6E, 0x79, 0xF3, 0xF6, 0xAA, 0x43, 0x12, 0xC4};  // TEST_VECTOR_NVM

// Bmp388Calib: the float coefficients of Bosch's compensation and its inversion
struct Bmp388Calib {
    double t1, t2, t3, p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11;

    static Bmp388Calib from_nvm(const uint8_t *n)
    {
        const auto u16 = [n](int i) { return static_cast<int>(n[i] | n[i + 1] << 8); };
        const auto s16 = [u16](int i) { return u16(i) & 0x8000 ? u16(i) - 65536 : u16(i); };
        const auto s8 = [n](int i) { return n[i] & 0x80 ? n[i] - 256 : static_cast<int>(n[i]); };
        const double two8 = 256.0, two20 = std::ldexp(1.0, 20), two29 = std::ldexp(1.0, 29);
        Bmp388Calib c{};
        c.t1 = u16(0) * two8;
        c.t2 = u16(2) / std::ldexp(1.0, 30);
        c.t3 = s8(4) / std::ldexp(1.0, 48);
        c.p1 = (s16(5) - (1 << 14)) / two20;
        c.p2 = (s16(7) - (1 << 14)) / two29;
        c.p3 = s8(9) / std::ldexp(1.0, 32);
        c.p4 = s8(10) / std::ldexp(1.0, 37);
        c.p5 = u16(11) * 8.0;
        c.p6 = u16(13) / 64.0;
        c.p7 = s8(15) / 256.0;
        c.p8 = s8(16) / std::ldexp(1.0, 15);
        c.p9 = s16(17) / std::ldexp(1.0, 48);
        c.p10 = s8(19) / std::ldexp(1.0, 48);
        c.p11 = s8(20) / std::ldexp(1.0, 65);
        return c;
    }

    double temperature(double ut) const
    {
        const double pd1 = ut - t1;
        return pd1 * t2 + pd1 * pd1 * t3;
    }

    // The temperature's terms of the pressure compensation, the same for every code
    // tried at one temperature (computed once per solve; the same operations in the
    // same order as the formula, so the same values).
    struct TempTerms {
        double out1, lin, quad;
    };
    bool temp_terms(double t, TempTerms &tm) const
    {
        double tt, ttt;
        if (!py_pow(t, 2.0, tt) || !py_pow(t, 3.0, ttt)) return false;
        tm.out1 = p5 + p6 * t + p7 * tt + p8 * ttt;
        tm.lin = p1 + p2 * t + p3 * tt + p4 * ttt;
        tm.quad = p9 + p10 * t;
        return true;
    }

    // pressure(up, t) for a float up (the Newton iterate): up**2, up**3 are float pows
    bool pressure(double up, const TempTerms &tm, double &out) const
    {
        double uu, uuu;
        const double out2 = up * tm.lin;
        if (!py_pow(up, 2.0, uu) || !py_pow(up, 3.0, uuu)) return false;
        const double out3 = uu * tm.quad + uuu * p11;
        out = tm.out1 + out2 + out3;
        return true;
    }

    // pressure(u, t) for an integer u (a candidate code): u**2, u**3 are exact integers,
    // converted to float (correctly rounded) where they meet a float. Beyond 2^42 only
    // whether that conversion overflows matters (every candidate there saturates alike).
    bool pressure_int(double u, const TempTerms &tm, double &out) const
    {
        const double out1 = tm.out1;
        const double out2 = u * tm.lin;
        double uu, uuu;
        if (std::fabs(u) < kTwo42) {
            const __int128 i = static_cast<int64_t>(u);
            uu = static_cast<double>(i * i);
            uuu = static_cast<double>(i * i * i);
        } else {
            if (std::fabs(u) > kCubeMax) return false;  // OverflowError: int too large to convert to float
            uu = u * u;
            uuu = uu * u;
        }
        out = out1 + out2 + (uu * tm.quad + uuu * p11);
        return true;
    }

    bool raw_temperature(double t_c, int32_t &out) const
    {
        if (t2 == 0.0) return false;
        double pd1 = t_c / t2;
        for (int k = 0; k < 20; ++k) {  // Newton on pd1 t2 + pd1^2 t3 = t
            const double f = pd1 * t2 + pd1 * pd1 * t3 - t_c;
            const double den = t2 + 2.0 * pd1 * t3;
            if (den == 0.0) return false;  // ZeroDivisionError
            pd1 -= f / den;
        }
        double base;
        if (!py_round(t1 + pd1, base)) return false;
        // min((base - 1, base, base + 1), key=...): the first of equal keys wins
        double best = base - 1.0, best_key = std::fabs(temperature(best) - t_c);
        for (double u : {base, base + 1.0}) {
            const double key = std::fabs(temperature(u) - t_c);
            if (key < best_key) best = u, best_key = key;
        }
        out = clip24(best);
        return true;
    }

    bool raw_pressure(double p_pa, double t_c, int32_t &out) const
    {
        TempTerms tm;
        if (!temp_terms(t_c, tm)) return false;
        double up = 8e6;
        for (int k = 0; k < 50; ++k) {
            const double h = 1.0;
            double hi, lo, mid;
            if (!pressure(up + h, tm, hi) || !pressure(up - h, tm, lo)) return false;
            const double d = (hi - lo) / (2.0 * h);
            if (!pressure(up, tm, mid)) return false;
            if (d == 0.0) return false;  // ZeroDivisionError
            const double step = (mid - p_pa) / d;
            up -= step;
            if (std::fabs(step) < 1e-6) break;
        }
        double base;
        if (!py_round(up, base)) return false;
        double best = base - 1.0, best_key;
        if (!pressure_int(best, tm, best_key)) return false;
        best_key = std::fabs(best_key - p_pa);
        for (double u : {base, base + 1.0}) {
            double key;
            if (!pressure_int(u, tm, key)) return false;
            key = std::fabs(key - p_pa);
            if (key < best_key) best = u, best_key = key;
        }
        out = clip24(best);
        return true;
    }
};

class Bmp388 : public RegisterDevice<Bmp388> {
    friend class RegisterDevice<Bmp388>;

public:
    static constexpr uint8_t CHIP_ID = 0x00, ERR_REG = 0x02, STATUS = 0x03, DATA_0 = 0x04, PWR_CTRL = 0x1B,
                             OSR = 0x1C, ODR = 0x1D, NVM = 0x31, CMD = 0x7E;
    BaroTruth truth;

    void reset()  // Bmp388.__init__
    {
        calib = Bmp388Calib::from_nvm(kBmp388Nvm);
        truth = BaroTruth();
        memo = Memo{};
        restart();
        power_on();
    }

private:
    // the reads of a transfer, with their side effects (RegisterDevice.read_block, after_read)
    void read_block(uint8_t *rx, uint16_t nrx)
    {
        bool err = false, press = false, temp = false;
        for (uint16_t i = 0; i < nrx; ++i) {
            rx[i] = regs[ptr];
            err |= ptr == ERR_REG;
            press |= ptr >= 0x04 && ptr <= 0x06;
            temp |= ptr >= 0x07 && ptr <= 0x09;
            ptr = next_pointer(ptr);
        }
        if (err) regs[ERR_REG] = 0;  // clear on read
        if (press) regs[STATUS] &= 0xDF;
        if (temp) regs[STATUS] &= 0xBF;
    }

    Bmp388Calib calib{};
    struct Memo {
        bool valid = false;
        BaroTruth truth;
        int32_t up = 0, ut = 0;
    } memo;
    int64_t done_at = -1;      // none (every real value is >= 234)
    int64_t next_normal = -1;  // none (every real value is >= 5000)

    void power_on()
    {
        std::memset(regs, 0, sizeof regs);
        regs[CHIP_ID] = 0x50;
        regs[STATUS] = 0x10;  // CMD_RDY
        regs[OSR] = 0x02;
        std::memcpy(&regs[NVM], kBmp388Nvm, sizeof kBmp388Nvm);
        done_at = next_normal = -1;
    }
    static bool read_only(uint8_t reg)
    {
        return reg == CHIP_ID || reg == ERR_REG || reg == STATUS || (reg >= 0x04 && reg < 0x0A) ||
               (reg >= NVM && reg < NVM + 21);
    }
    int64_t normal_period_us() const { return int64_t(5000) << (regs[ODR] & 0x1F); }
    int64_t measurement_us() const
    {
        const uint8_t osr = regs[OSR], pwr = regs[PWR_CTRL];
        int64_t t = 234;
        if (pwr & 0x01) t += 392 + (int64_t(1) << (osr & 7)) * 2000;
        if (pwr & 0x02) t += 313 + (int64_t(1) << ((osr >> 3) & 7)) * 2000;
        return t;
    }
    bool raw_codes(int32_t &up, int32_t &ut)
    {
        // the same truth (bit for bit) gives the same codes: a resting vehicle's
        // barometer latches one truth many times (the calibration never changes)
        if (memo.valid && std::memcmp(&memo.truth, &truth, sizeof truth) == 0) {
            up = memo.up;
            ut = memo.ut;
            return true;
        }
        if (!calib.raw_temperature(truth.temp_c, ut)) return false;
        const double t_lin = calib.temperature(static_cast<double>(ut));
        if (!calib.raw_pressure(truth.pressure_pa, t_lin, up)) return false;
        memo = Memo{true, truth, up, ut};
        return true;
    }
    bool latch()
    {
        int32_t up, ut;
        if (!raw_codes(up, ut)) return false;
        const uint8_t pwr = regs[PWR_CTRL];
        if (pwr & 0x01) {
            regs[0x04] = static_cast<uint8_t>(up & 0xFF);
            regs[0x05] = static_cast<uint8_t>((up >> 8) & 0xFF);
            regs[0x06] = static_cast<uint8_t>((up >> 16) & 0xFF);
            regs[STATUS] |= 0x20;
        }
        if (pwr & 0x02) {
            regs[0x07] = static_cast<uint8_t>(ut & 0xFF);
            regs[0x08] = static_cast<uint8_t>((ut >> 8) & 0xFF);
            regs[0x09] = static_cast<uint8_t>((ut >> 16) & 0xFF);
            regs[STATUS] |= 0x40;
        }
        return true;
    }
    bool tick(int64_t now_us)
    {
        if (done_at >= 0 && now_us >= done_at) {
            done_at = -1;
            if (!latch()) return false;
            regs[PWR_CTRL] &= 0x0F;  // forced -> sleep
        }
        if (((regs[PWR_CTRL] >> 4) & 3) == 3) {
            const int64_t period = normal_period_us();
            if (next_normal < 0) {
                next_normal = now_us + period;
            } else if (now_us >= next_normal) {
                if (!latch()) return false;
                next_normal += period * ((now_us - next_normal) / period + 1);
            }
        } else {
            next_normal = -1;
        }
        return true;
    }
    void write_register(uint8_t reg, uint8_t value)
    {
        if (reg == CMD) {
            if (value == 0xB6)
                power_on();
            else if (value != 0xB0)
                regs[ERR_REG] |= 0x02;  // CMD_ERR
            return;
        }
        if (!read_only(reg)) regs[reg] = value;
        if (reg == PWR_CTRL) {
            const int mode = (value >> 4) & 3;
            if ((mode == 1 || mode == 2) && (value & 0x03)) {
                done_at = now + measurement_us();
            } else if (mode == 3 && measurement_us() > normal_period_us()) {
                regs[ERR_REG] |= 0x04;  // CONF_ERR
                regs[PWR_CTRL] &= 0x0F;
            }
        }
    }
};

// what the chips of one simulated board hold (sim_instance.h)
struct BaroState {
    Bmp388 bmp388;
    Bmp180 bmp180;
    // 7-bit addresses the chips answer on Wire (port 0); kOff = off (the callback answers)
    uint8_t bmp388_addr = kOff, bmp180_addr = kOff;
    uint32_t refusals = 0;
};
BaroState &baros() { return state<BaroState>(); }

BaroTruth *baro_truth(int which)
{
    return which == AH_FAST_BMP388 ? &baros().bmp388.truth : which == AH_FAST_BMP180 ? &baros().bmp180.truth : nullptr;
}

bool baro_transfer(int which, uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx)
{
    return which == AH_FAST_BMP388 ? baros().bmp388.transfer(now_us, tx, ntx, rx, nrx)
                                   : baros().bmp180.transfer(now_us, tx, ntx, rx, nrx);
}

}  // namespace

int fast_baro_transfer(uint8_t port, uint8_t addr, uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx,
                       uint16_t nrx)
{
    if (!fast::on_wire(port, addr)) return fast_not_mine;
    int which;
    if (addr == baros().bmp388_addr)
        which = AH_FAST_BMP388;
    else if (addr == baros().bmp180_addr)
        which = AH_FAST_BMP180;
    else
        return fast_not_mine;
    return fast::bus_answer(baro_transfer(which, now_us, tx, ntx, rx, nrx), baros().refusals);
}

void fast_baros_off() { baros().bmp388_addr = baros().bmp180_addr = kOff; }

}  // namespace ah::sim

using namespace ah::sim;

extern "C" {

void ah_fast_baros_enable(uint8_t bmp388_addr, uint8_t bmp180_addr)
{
    baros().bmp388.reset();
    baros().bmp180.reset();
    baros().refusals = 0;
    fast::place_pair(bmp388_addr, bmp180_addr, baros().bmp388_addr, baros().bmp180_addr);
}

void ah_fast_baros_disable(void) { fast_baros_off(); }

int ah_fast_baros_set_truth(double pressure_pa, double temp_c)
{
    if (!std::isfinite(pressure_pa) || !std::isfinite(temp_c)) return -1;
    baros().bmp388.truth = baros().bmp180.truth = BaroTruth{pressure_pa, temp_c};
    return 0;
}

int ah_fast_baro_set_truth(int which, double pressure_pa, double temp_c)
{
    BaroTruth *t = baro_truth(which);
    if (!t || !std::isfinite(pressure_pa) || !std::isfinite(temp_c)) return -1;
    *t = BaroTruth{pressure_pa, temp_c};
    return 0;
}

int ah_fast_baro_truth(int which, double *out)
{
    const BaroTruth *t = baro_truth(which);
    if (!out || !t) return -1;
    out[0] = t->pressure_pa;
    out[1] = t->temp_c;
    return 0;
}

int ah_fast_baro_transfer(int which, uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx)
{
    if (!fast::buffers_ok(tx, ntx, rx, nrx) || (which != AH_FAST_BMP388 && which != AH_FAST_BMP180)) return -1;
    return fast::direct_answer(baro_transfer(which, now_us, tx, ntx, rx, nrx));
}

int ah_fast_baro_power_on(int which)
{
    if (which == AH_FAST_BMP388) baros().bmp388.reset();
    else if (which == AH_FAST_BMP180) baros().bmp180.reset();
    else return -1;
    return 0;
}

int ah_fast_baro_poke(int which, uint8_t reg, const uint8_t *data, uint16_t n)
{
    if (which == AH_FAST_BMP388) return fast::poke_regs(baros().bmp388, reg, data, n);
    if (which == AH_FAST_BMP180) return fast::poke_regs(baros().bmp180, reg, data, n);
    return -1;
}

int ah_fast_bmp180_raw_override(int64_t ut, int64_t up)
{
    if (ut > 0xFFFF || up > 0x7FFFF) return -1;
    baros().bmp180.raw_ut = ut < 0 ? -1 : ut;
    baros().bmp180.raw_up = up < 0 ? -1 : up;
    return 0;
}

int ah_fast_baro_regs(int which, uint8_t *out)
{
    if (!out) return -1;
    if (which == AH_FAST_BMP388) return fast::copy_regs(baros().bmp388, out);
    if (which == AH_FAST_BMP180) return fast::copy_regs(baros().bmp180, out);
    return -1;
}

uint32_t ah_fast_baros_refusals(void) { return baros().refusals; }

}  // extern "C"
