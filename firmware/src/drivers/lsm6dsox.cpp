// lsm6dsox.cpp — register map and sensitivities from the ST LSM6DSOX datasheet (ST lsm6dsox_reg.h).
#include "drivers/lsm6dsox.h"

#include "drivers/units.h"
#include "hal/hal.h"

namespace ah::drivers {
namespace {
constexpr uint8_t WHO_AM_I = 0x0F, CTRL1_XL = 0x10, CTRL2_G = 0x11, CTRL3_C = 0x12, CTRL9_XL = 0x18,
                  STATUS_REG = 0x1E;
constexpr uint8_t CTRL3_BDU = 0x40, CTRL3_IF_INC = 0x04, CTRL3_SW_RESET = 0x01;
constexpr uint8_t CTRL9_I3C_DISABLE = 0x02;
constexpr uint8_t STATUS_XLDA = 0x01, STATUS_GDA = 0x02;
}  // namespace

bool Lsm6dsox::attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg)
{
    attach_bus(bus, addr, cfg.timing);
    cfg_ = cfg;
    if (cfg.odr_code < 1 || cfg.odr_code > 10) return false;
    uint8_t fs_xl = 0;
    double mg = 0;
    switch (cfg.accel_range_g) {  // FS_XL: 00 2 g, 10 4 g, 11 8 g, 01 16 g
    case 2: fs_xl = 0; mg = 0.061; break;
    case 4: fs_xl = 2; mg = 0.122; break;
    case 8: fs_xl = 3; mg = 0.244; break;
    case 16: fs_xl = 1; mg = 0.488; break;
    default: return false;
    }
    uint8_t fs_g = 0;  // bits 3:1 (FS_G[1:0], FS_125)
    double mdps = 0;
    switch (cfg.gyro_range_dps) {
    case 125: fs_g = 1; mdps = 4.375; break;
    case 250: fs_g = 0; mdps = 8.75; break;
    case 500: fs_g = 2; mdps = 17.5; break;
    case 1000: fs_g = 4; mdps = 35.0; break;
    case 2000: fs_g = 6; mdps = 70.0; break;
    default: return false;
    }
    // a slow ODR must not look stale: allow three sample periods at least
    static constexpr uint32_t kPeriodUs[11] = {0, 80000, 38462, 19231, 9616, 4808, 2404, 1201, 601, 301, 151};
    if (timing_.stale_us < 3 * kPeriodUs[cfg.odr_code]) timing_.stale_us = 3 * kPeriodUs[cfg.odr_code];
    ctrl1_ = static_cast<uint8_t>(cfg.odr_code << 4 | fs_xl << 2);
    ctrl2_ = static_cast<uint8_t>(cfg.odr_code << 4 | fs_g << 1);
    accel_lsb_ = mg * 1e-3 * kStandardGravity;
    gyro_lsb_ = mdps * 1e-3 * kDegToRad;
    const ConfigStep steps[] = {
        {ConfigStep::expect, WHO_AM_I, kWhoAmI, kWhoAmI},
        {ConfigStep::write, CTRL3_C, CTRL3_SW_RESET, 0},
        {ConfigStep::poll, CTRL3_C, 0, CTRL3_SW_RESET},  // SW_RESET self-clears within ~50 us
        {ConfigStep::write_verify, CTRL3_C, CTRL3_BDU | CTRL3_IF_INC, 0},
        {ConfigStep::set_bits, CTRL9_XL, CTRL9_I3C_DISABLE, 0},
        {ConfigStep::write_verify, CTRL1_XL, ctrl1_, 0},
        {ConfigStep::write_verify, CTRL2_G, ctrl2_, 0},
    };
    return set_steps(steps, sizeof steps / sizeof steps[0]);
}

bool Lsm6dsox::probe()
{
    uint8_t id = 0;
    return read(WHO_AM_I, &id, 1) == hal::I2cStatus::ok && id == kWhoAmI;
}

bool Lsm6dsox::configure() { return run_all_steps() && finish(); }

bool Lsm6dsox::begin()
{
    begin_attempt();
    const uint32_t now = hal::micros();
    return begin_result(configure(), now);
}

void Lsm6dsox::reset() { set_offline(hal::micros() - timing_.retry_us); }

bool Lsm6dsox::update()
{
    if (!online()) {  // re-probe / re-configure one step per call
        const uint32_t t = hal::micros();
        if (offline_step(t)) begin_result(finish(), t);
        evaluate(hal::micros());
        return false;
    }
    // STATUS_REG, (0x1F), OUT_TEMP, OUTX_G..OUTZ_G, OUTX_A..OUTZ_A: one burst
    uint8_t b[16];
    const bool ok = read(STATUS_REG, b, sizeof b) == hal::I2cStatus::ok;
    const uint32_t now = hal::micros();
    bool fresh = false;
    if (ok && (b[0] & (STATUS_XLDA | STATUS_GDA))) {  // the burst clears both flags: take either
        bool sat = false;
        for (int i = 0; i < 3; ++i) {
            const int16_t g = le16(&b[4 + 2 * i]);
            const int16_t a = le16(&b[10 + 2 * i]);
            sat = sat || g == INT16_MAX || g == INT16_MIN || a == INT16_MAX || a == INT16_MIN;
            sample_.gyro[i] = g * gyro_lsb_;
            sample_.accel[i] = a * accel_lsb_;
        }
        sample_.temp_c = le16(&b[2]) / 256.0 + 25.0;
        sample_.t_us = now;
        sample_.saturated = sat;
        sample_taken(now);
        fresh = true;
    }
    evaluate(now);
    return fresh;
}

}  // namespace ah::drivers
