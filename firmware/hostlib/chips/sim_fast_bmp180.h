// sim_fast_bmp180.h — the BMP180 register model of sim_fast_baro.cpp (its only includer), with
// the truth both barometers take: BMP180 datasheet 3.3-3.5 (control register, conversion
// times, the integer compensation of figure 4, inverted by bisection). Host-only, no heap.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#include "py_float.h"
#include "sim_fast_common.h"

namespace ah::sim::baro_model {
using namespace pyfloat;

using fast::kOff;
using fast::RegisterDevice;

// the truth both barometers take, at power-on
struct BaroTruth {
    double pressure_pa = 101325.0, temp_c = 20.0;
};

// ------------------------------------------------------------------ BMP180
// Bmp180Calib: the datasheet's integer compensation (3.5 figure 4: >> floors, the divisions
// truncate, & works on two's complement) and its inversion by bisection. int64 holds
// every intermediate for 16-bit coefficients and codes.
struct Bmp180Calib {
    int64_t ac1 = 408, ac2 = -72, ac3 = -14383, ac4 = 32741, ac5 = 32757, ac6 = 23153, b1 = 6190, b2 = 4,
            mb = -32768, mc = -8711, md = 2868;  // Bmp180Calib.datasheet()

    void eeprom(uint8_t *out) const
    {
        const int64_t v[11] = {ac1, ac2, ac3, ac4, ac5, ac6, b1, b2, mb, mc, md};
        for (int i = 0; i < 11; ++i) {
            out[2 * i] = static_cast<uint8_t>((v[i] >> 8) & 0xFF);
            out[2 * i + 1] = static_cast<uint8_t>(v[i] & 0xFF);
        }
    }
    int64_t b5(int64_t ut) const
    {
        const int64_t x1 = ((ut - ac6) * ac5) >> 15;
        const int64_t d = x1 + md;
        const int64_t x2 = d ? (mc * 2048) / d : 0;  // C division, as _cdiv
        return x1 + x2;
    }
    int64_t ut_min() const
    {
        int64_t lo = 0, hi = 0xFFFF;
        while (lo < hi) {
            const int64_t mid = (lo + hi) / 2;
            if ((((mid - ac6) * ac5) >> 15) + md > 0) hi = mid;
            else lo = mid + 1;
        }
        return lo;
    }
    int64_t b3(int64_t ut, int oss) const
    {
        const int64_t b6 = b5(ut) - 4000;
        const int64_t x3 = ((b2 * ((b6 * b6) >> 12)) >> 11) + ((ac2 * b6) >> 11);
        return ((ac1 * 4 + x3) * (int64_t(1) << oss) + 2) / 4;
    }
    int64_t temperature_01c(int64_t ut) const { return (b5(ut) + 8) >> 4; }
    // false where the compensation divides by B4 = 0
    bool pressure_pa(int64_t ut, int64_t up, int oss, int64_t &out) const
    {
        const int64_t b6 = b5(ut) - 4000;
        int64_t x1 = (b2 * ((b6 * b6) >> 12)) >> 11;
        int64_t x2 = (ac2 * b6) >> 11;
        int64_t x3 = x1 + x2;
        const int64_t b3v = ((ac1 * 4 + x3) * (int64_t(1) << oss) + 2) / 4;
        x1 = (ac3 * b6) >> 13;
        x2 = (b1 * ((b6 * b6) >> 12)) >> 16;
        x3 = (x1 + x2 + 2) >> 2;
        const int64_t b4 = ((ac4 * ((x3 + 32768) & 0xFFFFFFFF)) & 0xFFFFFFFF) >> 15;
        const int64_t b7 = (((up - b3v) & 0xFFFFFFFF) * (50000 >> oss)) & 0xFFFFFFFF;
        if (b4 == 0) return false;
        const int64_t q = b7 < 0x80000000LL ? (b7 * 2) / b4 : (b7 / b4) * 2;
        const int64_t p = static_cast<int32_t>(static_cast<uint32_t>(q & 0xFFFFFFFF));  // _i32
        x1 = (p >> 8) * (p >> 8);
        x1 = (x1 * 3038) >> 16;
        x2 = (-7357 * p) >> 16;
        out = p + ((x1 + x2 + 3791) >> 4);
        return true;
    }
    int64_t raw_temperature(double t_c) const
    {
        const double target = t_c * 10.0;
        const int64_t umin = ut_min();
        int64_t lo = umin, hi = 0xFFFF;  // temperature rises with UT
        while (lo < hi) {
            const int64_t mid = (lo + hi) / 2;
            if (static_cast<double>(temperature_01c(mid)) < target) lo = mid + 1;
            else hi = mid;
        }
        const int64_t first = lo - 1 > umin ? lo - 1 : umin;
        const double k0 = std::fabs(static_cast<double>(temperature_01c(first)) - target);
        const double k1 = std::fabs(static_cast<double>(temperature_01c(lo)) - target);
        return k1 < k0 ? lo : first;
    }
    bool raw_pressure(double p_pa, int64_t ut, int oss, int64_t &out) const
    {
        const int64_t b3v = b3(ut, oss);
        int64_t lo = b3v > 0 ? b3v : 0, hi = (int64_t(1) << (16 + oss)) - 1;  // pressure rises with UP above B3
        int64_t p;
        while (lo < hi) {
            const int64_t mid = (lo + hi) / 2;
            if (!pressure_pa(ut, mid, oss, p)) return false;
            if (static_cast<double>(p) < p_pa) lo = mid + 1;
            else hi = mid;
        }
        const int64_t first = lo - 1 > 0 ? lo - 1 : 0;
        if (!pressure_pa(ut, first, oss, p)) return false;
        const double k0 = std::fabs(static_cast<double>(p) - p_pa);
        if (!pressure_pa(ut, lo, oss, p)) return false;
        const double k1 = std::fabs(static_cast<double>(p) - p_pa);
        out = k1 < k0 ? lo : first;
        return true;
    }
};

class Bmp180 : public RegisterDevice<Bmp180> {
    friend class RegisterDevice<Bmp180>;

public:
    static constexpr uint8_t CALIB = 0xAA, CHIP_ID = 0xD0, VERSION = 0xD1, SOFT_RESET = 0xE0, CTRL_MEAS = 0xF4,
                             OUT_MSB = 0xF6;
    BaroTruth truth;
    int64_t raw_ut = -1, raw_up = -1;  // >= 0: the conversions give these codes (a datasheet example)

    void reset()
    {
        calib = Bmp180Calib();
        truth = BaroTruth();
        raw_ut = raw_up = -1;
        restart();
        power_on();
    }

private:
    void read_block(uint8_t *rx, uint16_t nrx)
    {
        for (uint16_t i = 0; i < nrx; ++i) {  // no side effects of reading
            rx[i] = regs[ptr];
            ptr = next_pointer(ptr);
        }
    }

    Bmp180Calib calib;
    bool converting = false;
    bool conv_temp = false;
    int conv_oss = 0;
    int64_t conv_done_at = 0;

    static int64_t conversion_us(bool temp, int oss)
    {
        static constexpr int64_t kOss[4] = {4500, 7500, 13500, 25500};
        return temp ? 4500 : kOss[oss & 3];
    }
    void power_on()
    {
        std::memset(regs, 0, sizeof regs);
        calib.eeprom(&regs[CALIB]);
        regs[CHIP_ID] = 0x55;
        regs[VERSION] = 0x02;
        converting = false;
    }
    static bool read_only(uint8_t reg)
    {
        return (reg >= CALIB && reg < CALIB + 22) || reg == CHIP_ID || reg == VERSION ||
               (reg >= OUT_MSB && reg <= OUT_MSB + 2);
    }
    bool tick(int64_t now_us)
    {
        if (!converting || now_us < conv_done_at) return true;
        converting = false;
        regs[CTRL_MEAS] &= 0xDF;  // SCO back to 0
        const int64_t ut = raw_ut >= 0 ? raw_ut : calib.raw_temperature(truth.temp_c);
        if (conv_temp) {
            regs[OUT_MSB] = static_cast<uint8_t>(ut >> 8);
            regs[OUT_MSB + 1] = static_cast<uint8_t>(ut & 0xFF);
            return true;
        }
        int64_t up = raw_up;
        if (raw_up < 0 && !calib.raw_pressure(truth.pressure_pa, ut, conv_oss, up)) return false;
        const int64_t v = up << (8 - conv_oss);
        regs[OUT_MSB] = static_cast<uint8_t>((v >> 16) & 0xFF);
        regs[OUT_MSB + 1] = static_cast<uint8_t>((v >> 8) & 0xFF);
        regs[OUT_MSB + 2] = static_cast<uint8_t>(v & 0xFF);
        return true;
    }
    void write_register(uint8_t reg, uint8_t value)
    {
        if (reg == SOFT_RESET) {
            if (value == 0xB6) power_on();
            return;
        }
        if (reg == CTRL_MEAS) {
            if (value == 0x2E) {
                converting = true, conv_temp = true, conv_oss = 0;
                conv_done_at = now + conversion_us(true, 0);
            } else if ((value & 0x3F) == 0x34) {
                converting = true, conv_temp = false, conv_oss = value >> 6;
                conv_done_at = now + conversion_us(false, conv_oss);
            }
            regs[CTRL_MEAS] = converting ? static_cast<uint8_t>(value | 0x20) : value;
            return;
        }
        if (!read_only(reg)) regs[reg] = value;
    }
};

}  // namespace ah::sim::baro_model
