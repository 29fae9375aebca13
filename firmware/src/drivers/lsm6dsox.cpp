// lsm6dsox.cpp — register map and sensitivities from the ST LSM6DSOX datasheet (ST lsm6dsox_reg.h).
#include "drivers/lsm6dsox.h"

#include "drivers/units.h"
#include "hal/hal.h"
#include "hal/flashmem.h"

namespace ah::drivers {
namespace {
constexpr uint8_t WHO_AM_I = 0x0F, CTRL1_XL = 0x10, CTRL2_G = 0x11, CTRL3_C = 0x12, CTRL9_XL = 0x18,
                  STATUS_REG = 0x1E;
constexpr uint8_t CTRL3_BDU = 0x40, CTRL3_IF_INC = 0x04, CTRL3_SW_RESET = 0x01;
constexpr uint8_t CTRL9_I3C_DISABLE = 0x02;
constexpr uint8_t STATUS_XLDA = 0x01, STATUS_GDA = 0x02;
// FS_XL (CTRL1_XL bits 3:2: 00 2 g, 10 4 g, 11 8 g, 01 16 g) and the sensitivities [mg/LSB]
constexpr FullScale kAccelScales[] = {{2, 0, 0.061 * 1e-3 * kStandardGravity}, {4, 2, 0.122 * 1e-3 * kStandardGravity},
                                      {8, 3, 0.244 * 1e-3 * kStandardGravity}, {16, 1, 0.488 * 1e-3 * kStandardGravity}};
// CTRL2_G bits 3:1 (FS_G[1:0], FS_125) and the sensitivities [mdps/LSB]
constexpr FullScale kGyroScales[] = {{125, 1, 4.375 * 1e-3 * kDegToRad}, {250, 0, 8.75 * 1e-3 * kDegToRad},
                                     {500, 2, 17.5 * 1e-3 * kDegToRad}, {1000, 4, 35.0 * 1e-3 * kDegToRad},
                                     {2000, 6, 70.0 * 1e-3 * kDegToRad}};
}  // namespace

bool Lsm6dsox::attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg)
{
    attach_bus(bus, addr, cfg.timing);
    cfg_ = cfg;
    if (cfg.odr_code < 1 || cfg.odr_code > 10) return false;
    const FullScale *a = find_scale(kAccelScales, cfg.accel_range_g);
    const FullScale *g = find_scale(kGyroScales, cfg.gyro_range_dps);
    if (!a || !g) return false;
    // a slow ODR must not look stale: allow three sample periods at least
    static constexpr uint32_t kPeriodUs[11] = {0, 80000, 38462, 19231, 9616, 4808, 2404, 1201, 601, 301, 151};
    if (timing_.stale_us < 3 * kPeriodUs[cfg.odr_code]) timing_.stale_us = 3 * kPeriodUs[cfg.odr_code];
    ctrl1_ = static_cast<uint8_t>(cfg.odr_code << 4 | a->code << 2);
    ctrl2_ = static_cast<uint8_t>(cfg.odr_code << 4 | g->code << 1);
    accel_lsb_ = a->lsb;
    gyro_lsb_ = g->lsb;
    const ConfigStep steps[] = {
        {ConfigStep::expect, WHO_AM_I, kWhoAmI, kWhoAmI},
        {ConfigStep::write, CTRL3_C, CTRL3_SW_RESET, 0},
        {ConfigStep::poll, CTRL3_C, 0, CTRL3_SW_RESET},  // SW_RESET self-clears within ~50 us
        {ConfigStep::write_verify, CTRL3_C, CTRL3_BDU | CTRL3_IF_INC, 0},
        {ConfigStep::set_bits, CTRL9_XL, CTRL9_I3C_DISABLE, 0},
        {ConfigStep::write_verify, CTRL1_XL, ctrl1_, 0},
        {ConfigStep::write_verify, CTRL2_G, ctrl2_, 0},
    };
    return set_steps(steps);
}

AH_FLASHMEM bool Lsm6dsox::probe() { return probe_id(WHO_AM_I, kWhoAmI); }

bool Lsm6dsox::update()
{
    if (offline_pass()) return false;  // re-probe / re-configure one step per call
    // STATUS_REG, (0x1F), OUT_TEMP, OUTX_G..OUTZ_G, OUTX_A..OUTZ_A: one burst
    uint8_t b[16];
    // the burst clears both flags: take either
    return take_sample(read_burst_when_ready(STATUS_REG, STATUS_XLDA | STATUS_GDA, b, sizeof b), [&] {
        const bool sat_g = axes16(&b[4], false, gyro_lsb_, sample_.gyro);
        sample_.temp_c = le16(&b[2]) / 256.0 + 25.0;
        return axes16(&b[10], false, accel_lsb_, sample_.accel) || sat_g;
    });
}

}  // namespace ah::drivers
