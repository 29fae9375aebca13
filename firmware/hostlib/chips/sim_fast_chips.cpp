// sim_fast_chips.cpp — C++ register models of the IMUs (LSM6DSOX datasheet 9; MPU-6000/6050
// register map 4) and magnetometers (LIS3MDL datasheet 7; HMC5883L datasheet, register
// descriptions) on the sim I2C bus, answering it directly so that the lockstep SITL pays no
// Python callback per transfer. tests/firmware/hostlib/test_chip_*_datasheet.py hold them to
// the datasheets' register tables and the firmware drivers. Host-only (firmware/hostlib):
// one of each chip per simulation instance, no heap.
#include "sim_fast_chips.h"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "sim_fast_common.h"
#include "../hal/sim_hal.h"
#include "../hal/sim_instance.h"

namespace ah::sim {
namespace {

using fast::kOff;
using fast::OdrClock;
using fast::put_be;
using fast::put_le;
using fast::quantize;
using fast::RegisterDevice;

constexpr double kG0 = 9.80665;
constexpr double kPi = 3.141592653589793;  // math.pi

struct Truth {
    double f[3] = {0.0, 0.0, kG0};  // specific force [m/s^2], chip frame
    double w[3] = {0.0, 0.0, 0.0};  // rate [rad/s]
    double temp_c = 25.0;
};

// ------------------------------------------------------------------ LSM6DSOX
class Lsm6dsox : public RegisterDevice<Lsm6dsox> {
    friend class RegisterDevice<Lsm6dsox>;

public:
    static constexpr uint8_t WHO_AM_I = 0x0F, CTRL1_XL = 0x10, CTRL2_G = 0x11, CTRL3_C = 0x12, CTRL9_XL = 0x18,
                             STATUS_REG = 0x1E, OUT_TEMP_L = 0x20;
    static constexpr int64_t kResetUs = 50;
    Truth truth;

    void power_on()
    {
        std::memset(regs, 0, sizeof regs);
        regs[WHO_AM_I] = 0x6C;
        regs[CTRL3_C] = 0x04;  // IF_INC
        regs[CTRL9_XL] = 0xE0;
        xl_clock = OdrClock();
        g_clock = OdrClock();
    }
    void reset()
    {
        truth = Truth();
        restart();
        reset_until = -1;
        power_on();
    }

private:
    // the reads of a transfer, with their side effects (RegisterDevice.read_block, after_read)
    void read_block(uint8_t *rx, uint16_t nrx)
    {
        bool xl = false, g = false, t = false;
        if ((regs[CTRL3_C] & 0x04) && ptr + nrx <= 256) {
            // IF_INC without wrapping (every burst of the driver): the same bytes and flags
            // as the register-by-register loop below, by ranges
            const unsigned a = ptr, b = a + nrx;
            std::memcpy(rx, &regs[a], nrx);
            if (reset_until >= 0 && a <= CTRL3_C && CTRL3_C < b) rx[CTRL3_C - a] |= 0x01;
            xl = a < 0x2E && b > 0x28;
            g = a < 0x28 && b > 0x22;
            t = a < 0x22 && b > 0x20;
            ptr = static_cast<uint8_t>(b);
            nrx = 0;
        }
        for (uint16_t i = 0; i < nrx; ++i) {
            uint8_t v = regs[ptr];
            if (ptr == CTRL3_C && reset_until >= 0) v |= 0x01;  // SW_RESET shows while it runs
            rx[i] = v;
            xl |= ptr >= 0x28 && ptr < 0x2E;
            g |= ptr >= 0x22 && ptr < 0x28;
            t |= ptr == 0x20 || ptr == 0x21;
            ptr = next_pointer(ptr);
        }
        if (xl) regs[STATUS_REG] &= 0xFE;
        if (g) regs[STATUS_REG] &= 0xFD;
        if (t) regs[STATUS_REG] &= 0xFB;
    }

    OdrClock xl_clock, g_clock;
    int64_t reset_until = -1;

    static double odr_hz(uint8_t code)
    {
        static constexpr double kOdr[16] = {0.0,   12.5,   26.0,   52.0,   104.0, 208.0, 416.0, 833.0,
                                            1666.0, 3333.0, 6666.0, 0.0,    0.0,   0.0,   0.0,   0.0};
        return kOdr[code & 15];
    }
    static bool read_only(uint8_t reg) { return reg == WHO_AM_I || reg == STATUS_REG || (reg >= 0x20 && reg < 0x2E); }
    uint8_t next_pointer(uint8_t reg) const { return regs[CTRL3_C] & 0x04 ? static_cast<uint8_t>(reg + 1) : reg; }
    void write_register(uint8_t reg, uint8_t value)
    {
        if (reg == CTRL3_C && (value & 0x01)) {
            reset_until = static_cast<int64_t>(now) + kResetUs;
            return;
        }
        if (!read_only(reg)) regs[reg] = value;
    }
    bool tick(uint32_t now_us)
    {
        if (reset_until >= 0 && reset_until <= static_cast<int64_t>(now_us)) {
            reset_until = -1;
            power_on();
        }
        const double odr_xl = odr_hz(regs[CTRL1_XL] >> 4), odr_g = odr_hz(regs[CTRL2_G] >> 4);
        if (odr_xl == odr_g) {  // one internal clock: both outputs update together
            if (xl_clock.due(now_us, odr_xl)) {
                latch_xl();
                return latch_g();
            }
            return true;
        }
        if (xl_clock.due(now_us, odr_xl)) latch_xl();
        if (g_clock.due(now_us, odr_g)) return latch_g();
        return true;
    }
    void latch_xl()
    {
        static constexpr double kMg[4] = {0.061, 0.488, 0.122, 0.244};  // FS_XL code -> mg/LSB
        const double lsb = kMg[(regs[CTRL1_XL] >> 2) & 3] * 1e-3 * kG0;
        for (int k = 0; k < 3; ++k) put_le(&regs[0x28 + 2 * k], quantize(truth.f[k], lsb));
        put_le(&regs[OUT_TEMP_L], quantize(truth.temp_c - 25.0, 1.0 / 256));
        regs[STATUS_REG] |= 0x05;
    }
    bool latch_g()
    {
        // bits 3:1 -> mdps/LSB; codes 3, 5, 7 are no full scale of the datasheet (refused)
        static constexpr double kMdps[8] = {8.75, 4.375, 17.5, -1.0, 35.0, -1.0, 70.0, -1.0};
        const double mdps = kMdps[(regs[CTRL2_G] >> 1) & 7];
        if (mdps < 0.0) return false;
        const double lsb = mdps * 1e-3 * kPi / 180.0;
        for (int k = 0; k < 3; ++k) put_le(&regs[0x22 + 2 * k], quantize(truth.w[k], lsb));
        regs[STATUS_REG] |= 0x02;
        return true;
    }
};

// ------------------------------------------------------------------ MPU6050
class Mpu6050 : public RegisterDevice<Mpu6050> {
    friend class RegisterDevice<Mpu6050>;

public:
    static constexpr uint8_t SMPLRT_DIV = 0x19, CONFIG = 0x1A, GYRO_CONFIG = 0x1B, ACCEL_CONFIG = 0x1C,
                             INT_PIN_CFG = 0x37, INT_ENABLE = 0x38, INT_STATUS = 0x3A, ACCEL_XOUT_H = 0x3B,
                             USER_CTRL = 0x6A, PWR_MGMT_1 = 0x6B, WHO_AM_I = 0x75;
    Truth truth;

    void power_on()  // the sample clock runs on
    {
        std::memset(regs, 0, sizeof regs);
        regs[WHO_AM_I] = 0x68;
        regs[PWR_MGMT_1] = 0x40;  // SLEEP after power-up
    }
    void reset()
    {
        truth = Truth();
        restart();
        clock = OdrClock();
        power_on();
    }
    bool bypass() const { return (regs[INT_PIN_CFG] & 0x02) && !(regs[USER_CTRL] & 0x20); }

private:
    void read_block(uint8_t *rx, uint16_t nrx)
    {
        bool status = false;
        if (ptr + nrx <= 256) {  // no wrap (every burst of the driver): the loop's bytes and flag by range
            std::memcpy(rx, &regs[ptr], nrx);
            status = ptr <= INT_STATUS && INT_STATUS < ptr + nrx;
            ptr = static_cast<uint8_t>(ptr + nrx);
            nrx = 0;
        }
        for (uint16_t i = 0; i < nrx; ++i) {
            rx[i] = regs[ptr];
            status |= ptr == INT_STATUS;
            ptr = next_pointer(ptr);
        }
        if (status) regs[INT_STATUS] = 0;  // DATA_RDY clears when INT_STATUS is read
    }

    OdrClock clock;

    static bool read_only(uint8_t reg) { return reg == WHO_AM_I || reg == INT_STATUS || (reg >= 0x3B && reg < 0x49); }
    void write_register(uint8_t reg, uint8_t value)
    {
        if (reg == PWR_MGMT_1 && (value & 0x80)) {  // DEVICE_RESET
            power_on();
            return;
        }
        if (!read_only(reg)) regs[reg] = value;
    }
    double sample_rate_hz() const
    {
        if (regs[PWR_MGMT_1] & 0x40) return 0.0;
        const uint8_t dlpf = regs[CONFIG] & 7;
        const double gyro_rate = (dlpf == 0 || dlpf == 7) ? 8000.0 : 1000.0;
        return gyro_rate / (1 + regs[SMPLRT_DIV]);
    }
    bool tick(uint32_t now_us)  // (true: nothing here refuses)
    {
        if (!clock.due(now_us, sample_rate_hz())) return true;
        static constexpr double kLsbPerDps[4] = {131.0, 65.5, 32.8, 16.4};
        const double a = kG0 / (16384 >> ((regs[ACCEL_CONFIG] >> 3) & 3));
        const double g = kPi / 180.0 / kLsbPerDps[(regs[GYRO_CONFIG] >> 3) & 3];
        // ACCEL_XOUT_H .. GYRO_ZOUT_L: ax ay az temp gx gy gz, big-endian 16-bit
        for (int k = 0; k < 3; ++k) put_be(&regs[ACCEL_XOUT_H + 2 * k], quantize(truth.f[k], a));
        put_be(&regs[0x41], quantize(truth.temp_c - 36.53, 1.0 / 340));
        for (int k = 0; k < 3; ++k) put_be(&regs[0x43 + 2 * k], quantize(truth.w[k], g));
        if (regs[INT_ENABLE] & 0x01) regs[INT_STATUS] |= 0x01;
        return true;
    }
};

// ------------------------------------------------------------------ LIS3MDL
class Lis3mdl : public RegisterDevice<Lis3mdl> {
    friend class RegisterDevice<Lis3mdl>;

public:
    static constexpr uint8_t WHO_AM_I = 0x0F, CTRL_REG1 = 0x20, CTRL_REG2 = 0x21, CTRL_REG3 = 0x22,
                             STATUS_REG = 0x27, OUT_X_L = 0x28, TEMP_OUT_L = 0x2E;
    double field[3] = {2e-5, 0.0, -4e-5};  // [T], chip frame
    double temp_c = 25.0;

    void power_on()  // the sample clock and the increment flag run on
    {
        std::memset(regs, 0, sizeof regs);
        regs[WHO_AM_I] = 0x3D;
        regs[CTRL_REG1] = 0x10;
        regs[CTRL_REG3] = 0x03;  // power-down
    }
    void reset()
    {
        field[0] = 2e-5, field[1] = 0.0, field[2] = -4e-5;
        temp_c = 25.0;
        restart();
        inc = false;
        clock = OdrClock();
        power_on();
    }
private:
    void read_block(uint8_t *rx, uint16_t nrx)
    {
        bool out = false;
        if (inc && ptr + nrx <= 128) {  // auto-increment without wrap: the loop's bytes and flag by range
            std::memcpy(rx, &regs[ptr], nrx);
            out = ptr < OUT_X_L + 6 && ptr + nrx > OUT_X_L;
            ptr = static_cast<uint8_t>((ptr + nrx) & 0x7F);
            nrx = 0;
        }
        for (uint16_t i = 0; i < nrx; ++i) {
            rx[i] = regs[ptr];
            out |= ptr >= OUT_X_L && ptr < OUT_X_L + 6;
            ptr = next_pointer(ptr);
        }
        if (out) regs[STATUS_REG] = 0;
    }

    OdrClock clock;
    bool inc = false;

    void set_pointer(uint8_t sub_address)
    {
        inc = (sub_address & 0x80) != 0;  // auto-increment only with sub-address bit 7
        ptr = sub_address & 0x7F;
    }
    uint8_t next_pointer(uint8_t reg) const { return inc ? static_cast<uint8_t>((reg + 1) & 0x7F) : reg; }
    static bool read_only(uint8_t reg) { return reg == WHO_AM_I || reg == STATUS_REG || (reg >= 0x28 && reg < 0x30); }
    void write_register(uint8_t reg, uint8_t value)
    {
        if (reg == CTRL_REG2 && (value & 0x04)) {  // SOFT_RST: registers to defaults, bit self-clears
            power_on();
            return;
        }
        if (!read_only(reg)) regs[reg] = value;
    }
    double odr_hz() const
    {
        static constexpr double kDo[8] = {0.625, 1.25, 2.5, 5.0, 10.0, 20.0, 40.0, 80.0};
        static constexpr double kFast[4] = {1000.0, 560.0, 300.0, 155.0};
        if ((regs[CTRL_REG3] & 0x03) != 0) return 0.0;  // single or power-down
        const uint8_t r1 = regs[CTRL_REG1];
        return (r1 & 0x02) ? kFast[(r1 >> 5) & 3] : kDo[(r1 >> 2) & 7];
    }
    bool tick(uint32_t now_us)  // (true: nothing here refuses)
    {
        if (!clock.due(now_us, odr_hz())) return true;
        static constexpr double kLsbPerGauss[4] = {6842.0, 3421.0, 2281.0, 1711.0};
        const double lsb = 1e-4 / kLsbPerGauss[(regs[CTRL_REG2] >> 5) & 3];
        for (int i = 0; i < 3; ++i) put_le(&regs[OUT_X_L + 2 * i], quantize(field[i], lsb));
        if (regs[CTRL_REG1] & 0x80) put_le(&regs[TEMP_OUT_L], quantize(temp_c - 25.0, 1.0 / 8));
        const uint8_t st = regs[STATUS_REG];
        regs[STATUS_REG] = static_cast<uint8_t>(st | 0x0F | ((st & 0x08) ? 0xF0 : 0x00));
        return true;
    }
};

// ------------------------------------------------------------------ HMC5883L
class Hmc5883l : public RegisterDevice<Hmc5883l> {
    friend class RegisterDevice<Hmc5883l>;

public:
    static constexpr uint8_t CONFIG_A = 0x00, CONFIG_B = 0x01, MODE = 0x02, DATA = 0x03, STATUS = 0x09;
    static constexpr int64_t kSingleUs = 6000;
    double field[3] = {2e-5, 0.0, -4e-5};

    void reset()
    {
        std::memset(regs, 0, sizeof regs);
        regs[CONFIG_A] = 0x10, regs[CONFIG_B] = 0x20, regs[MODE] = 0x01;
        regs[0x0A] = 'H', regs[0x0B] = '4', regs[0x0C] = '3';
        field[0] = 2e-5, field[1] = 0.0, field[2] = -4e-5;
        restart();
        clock = OdrClock();
        single_at = -1;
    }
private:
    void read_block(uint8_t *rx, uint16_t nrx)
    {
        bool data = false;
        for (uint16_t i = 0; i < nrx; ++i) {
            rx[i] = regs[ptr];
            data |= ptr >= 0x03 && ptr < 0x09;
            ptr = next_pointer(ptr);
        }
        if (data) regs[STATUS] &= 0xFE;
    }

    OdrClock clock;
    int64_t single_at = -1;  // no single measurement under way

    static uint8_t next_pointer(uint8_t reg)
    {
        if (reg == 0x08) return 0x03;
        return reg >= 0x0C ? uint8_t(0x00) : static_cast<uint8_t>(reg + 1);
    }
    void write_register(uint8_t reg, uint8_t value)
    {
        if (!(reg >= 0x03 && reg < 0x0D)) regs[reg] = value;
        if (reg == MODE && (value & 3) == 1) single_at = static_cast<int64_t>(now) + kSingleUs;
    }
    void measure()
    {
        static constexpr double kLsbPerGauss[8] = {1370.0, 1090.0, 820.0, 660.0, 440.0, 390.0, 330.0, 230.0};
        const double lsb = 1e-4 / kLsbPerGauss[regs[CONFIG_B] >> 5];
        static constexpr int kOrder[3] = {0, 2, 1};  // register order X, Z, Y
        for (int k = 0; k < 3; ++k) {
            const double v = std::nearbyint(field[kOrder[k]] / lsb);
            const int16_t code = (v >= -2048.0 && v <= 2047.0) ? static_cast<int16_t>(v) : int16_t(-4096);  // overflow
            put_be(&regs[DATA + 2 * k], code);
        }
        regs[STATUS] |= 0x01;
    }
    bool tick(uint32_t now_us)  // (true: nothing here refuses)
    {
        static constexpr double kDo[8] = {0.75, 1.5, 3.0, 7.5, 15.0, 30.0, 75.0, 0.0};
        if ((regs[MODE] & 3) == 0) {
            if (clock.due(now_us, kDo[(regs[CONFIG_A] >> 2) & 7])) measure();
        } else {
            clock.started = false;
        }
        if (single_at >= 0 && static_cast<int64_t>(now_us) >= single_at) {
            single_at = -1;
            measure();
            regs[MODE] = static_cast<uint8_t>((regs[MODE] & 0xFC) | 0x02);  // back to idle
        }
        return true;
    }
};

// what the chips of one simulated board hold (sim_instance.h)
struct ImuMagState {
    Lsm6dsox lsm;
    Mpu6050 mpu;
    Lis3mdl lis;
    Hmc5883l hmc;
    // 7-bit addresses the fast chips answer on Wire (port 0); kOff = off (the callback answers)
    uint8_t lis_addr = kOff, hmc_addr = kOff;
    uint8_t lsm_addr = kOff, mpu_addr = kOff;
    uint32_t refusals = 0;
};
ImuMagState &chips() { return state<ImuMagState>(); }

bool finite3(const double v[3]) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

}  // namespace

int fast_chip_transfer(uint8_t port, uint8_t addr, uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx,
                       uint16_t nrx)
{
    if (!fast::on_wire(port, addr)) return fast_not_mine;
    ImuMagState &c = chips();  // one instance lookup a transfer
    bool ok;
    if (addr == c.lsm_addr)
        ok = c.lsm.transfer(now_us, tx, ntx, rx, nrx);
    else if (addr == c.mpu_addr)
        ok = c.mpu.transfer(now_us, tx, ntx, rx, nrx);
    else if (addr == c.lis_addr)
        ok = c.lis.transfer(now_us, tx, ntx, rx, nrx);
    else if (addr == c.hmc_addr) {
        // the GY-87 magnetometer is on the host bus only through the MPU6050's bypass
        if (c.mpu_addr == kOff || !c.mpu.bypass()) return cb_nak_addr;
        ok = c.hmc.transfer(now_us, tx, ntx, rx, nrx);
    } else
        return fast_baro_transfer(port, addr, now_us, tx, ntx, rx, nrx);  // sim_fast_baro.cpp, or not mine
    return fast::bus_answer(ok, c.refusals);
}

void fast_chips_off()
{
    chips().lsm_addr = chips().mpu_addr = chips().lis_addr = chips().hmc_addr = kOff;
    fast_baros_off();
}

}  // namespace ah::sim

using namespace ah::sim;

extern "C" {

// Put both chips at power-on with default truth and let them answer on Wire at these
// addresses (0xFF: that chip stays with the callback). Setting the I2C callback turns
// them off again, so a driver test that brings its own simulators never meets them.
void ah_fast_chips_enable(uint8_t lsm_addr, uint8_t mpu_addr)
{
    chips().lsm.reset();
    chips().mpu.reset();
    chips().refusals = 0;
    fast::place_pair(lsm_addr, mpu_addr, chips().lsm_addr, chips().mpu_addr);
    chips().lis_addr = chips().hmc_addr = kOff;  // the magnetometers: ah_fast_mags_enable
}

void ah_fast_chips_disable(void) { fast_chips_off(); }

// One call per step: the same specific force [m/s^2] and rate [rad/s] (chip frame)
// into both chips. -1 and nothing changed when a value is not finite.
int ah_fast_imu_set_truth(double fx, double fy, double fz, double wx, double wy, double wz)
{
    const double f[3] = {fx, fy, fz}, w[3] = {wx, wy, wz};
    if (!finite3(f) || !finite3(w)) return -1;
    std::memcpy(chips().lsm.truth.f, f, sizeof f);
    std::memcpy(chips().lsm.truth.w, w, sizeof w);
    std::memcpy(chips().mpu.truth.f, f, sizeof f);
    std::memcpy(chips().mpu.truth.w, w, sizeof w);
    return 0;
}

// which: 0 = LSM6DSOX, 1 = MPU6050. Truth of one chip (temperature included); -1 when
// not finite or which is unknown.
int ah_fast_chip_set_truth(int which, const double f[3], const double w[3], double temp_c)
{
    if (!f || !w || !finite3(f) || !finite3(w) || !std::isfinite(temp_c)) return -1;
    Truth *t = which == 0 ? &chips().lsm.truth : which == 1 ? &chips().mpu.truth : nullptr;
    if (!t) return -1;
    std::memcpy(t->f, f, sizeof t->f);
    std::memcpy(t->w, w, sizeof t->w);
    t->temp_c = temp_c;
    return 0;
}

// One transfer straight to a chip (what the bus does), for tests: 0 ok, 2 when the
// chip refused (the transfer stops there), -1 bad arguments.
int ah_fast_chip_transfer(int which, uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx)
{
    if (!fast::buffers_ok(tx, ntx, rx, nrx) || (which != 0 && which != 1)) return -1;
    const bool ok = which == 0 ? chips().lsm.transfer(now_us, tx, ntx, rx, nrx) : chips().mpu.transfer(now_us, tx, ntx, rx, nrx);
    return fast::direct_answer(ok);
}

// The register file and pointer of one chip (0 LSM6DSOX, 1 MPU6050, 2 LIS3MDL, 3 HMC5883L;
// 256 bytes into out); -1 when which is unknown.
int ah_fast_chip_regs(int which, uint8_t *out)
{
    if (!out) return -1;
    switch (which) {
    case 0: return fast::copy_regs(chips().lsm, out);
    case 1: return fast::copy_regs(chips().mpu, out);
    case 2: return fast::copy_regs(chips().lis, out);
    case 3: return fast::copy_regs(chips().hmc, out);
    default: return -1;
    }
}

// The magnetometers: LIS3MDL and the GY-87's HMC5883L (behind the MPU6050's bypass, so
// only with the fast MPU6050 on) at power-on, answering Wire at these addresses (0xFF: off).
// Call after ah_fast_chips_enable (which turns them off).
void ah_fast_mags_enable(uint8_t lis_addr, uint8_t hmc_addr)
{
    chips().lis.reset();
    chips().hmc.reset();
    fast::place_pair(lis_addr, hmc_addr, chips().lis_addr, chips().hmc_addr, chips().lsm_addr, chips().mpu_addr);
}

// One call every field update: the same field [T] (chip frame) into both magnetometers;
// -1 and nothing changed when not finite.
int ah_fast_mags_set_field(double x, double y, double z)
{
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return -1;
    chips().lis.field[0] = chips().hmc.field[0] = x;
    chips().lis.field[1] = chips().hmc.field[1] = y;
    chips().lis.field[2] = chips().hmc.field[2] = z;
    return 0;
}

// For tests: the truth of one magnetometer (2 LIS3MDL with temperature, 3 HMC5883L) and one
// transfer straight to it (0 ok, -1 bad arguments).
int ah_fast_mag_set_truth(int which, double x, double y, double z, double temp_c)
{
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(temp_c)) return -1;
    double *f = which == 2 ? chips().lis.field : which == 3 ? chips().hmc.field : nullptr;
    if (!f) return -1;
    f[0] = x, f[1] = y, f[2] = z;
    if (which == 2) chips().lis.temp_c = temp_c;
    return 0;
}
int ah_fast_mag_transfer(int which, uint32_t now_us, const uint8_t *tx, uint16_t ntx, uint8_t *rx, uint16_t nrx)
{
    if (!fast::buffers_ok(tx, ntx, rx, nrx) || (which != 2 && which != 3)) return -1;
    if (which == 2) chips().lis.transfer(now_us, tx, ntx, rx, nrx);
    else chips().hmc.transfer(now_us, tx, ntx, rx, nrx);
    return 0;
}

// One chip (0..3) back to power-on with default truth, its bus address kept; raw bytes into its
// register file. -1 when which is unknown (or the bytes run past the file).
int ah_fast_chip_power_on(int which)
{
    switch (which) {
    case 0: chips().lsm.reset(); return 0;
    case 1: chips().mpu.reset(); return 0;
    case 2: chips().lis.reset(); return 0;
    case 3: chips().hmc.reset(); return 0;
    default: return -1;
    }
}
int ah_fast_chip_poke(int which, uint8_t reg, const uint8_t *data, uint16_t n)
{
    switch (which) {
    case 0: return fast::poke_regs(chips().lsm, reg, data, n);
    case 1: return fast::poke_regs(chips().mpu, reg, data, n);
    case 2: return fast::poke_regs(chips().lis, reg, data, n);
    case 3: return fast::poke_regs(chips().hmc, reg, data, n);
    default: return -1;
    }
}

// MPU6050 INT_PIN_CFG.I2C_BYPASS_EN and not USER_CTRL.I2C_MST_EN: the GY-87 magnetometer
// is on the host bus (the Python bus gates the HMC5883L with this).
int ah_fast_mpu_bypass(void) { return chips().mpu.bypass() ? 1 : 0; }

// Transfers the fast chips refused (a gyro full-scale code without a scale, see latch_g).
uint32_t ah_fast_chips_refusals(void) { return chips().refusals; }

}  // extern "C"
