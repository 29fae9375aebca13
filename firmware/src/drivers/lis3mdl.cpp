// lis3mdl.cpp — register map and sensitivities from the ST LIS3MDL datasheet (ST lis3mdl_reg.h).
#include "drivers/lis3mdl.h"

#include "drivers/units.h"
#include "hal/hal.h"

namespace ah::drivers {
namespace {
constexpr uint8_t WHO_AM_I = 0x0F, CTRL_REG1 = 0x20, CTRL_REG2 = 0x21, CTRL_REG3 = 0x22, CTRL_REG4 = 0x23,
                  CTRL_REG5 = 0x24, STATUS_REG = 0x27, TEMP_OUT_L = 0x2E;
constexpr uint8_t AUTO_INC = 0x80;  // I2C sub-address bit 7: increment in multi-byte reads
constexpr uint8_t REG1_TEMP_EN = 0x80, REG1_FAST_ODR = 0x02, REG2_SOFT_RST = 0x04, REG5_BDU = 0x40;
constexpr uint8_t STATUS_ZYXDA = 0x08;
}  // namespace

bool Lis3mdl::attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg)
{
    attach_bus(bus, addr, cfg.timing);
    if (cfg.perf_mode > 3) return false;
    uint8_t fs = 0;
    double lsb_per_gauss = 0;
    switch (cfg.range_gauss) {
    case 4: fs = 0; lsb_per_gauss = 6842; break;
    case 8: fs = 1; lsb_per_gauss = 3421; break;
    case 12: fs = 2; lsb_per_gauss = 2281; break;
    case 16: fs = 3; lsb_per_gauss = 1711; break;
    default: return false;
    }
    ctrl1_ = static_cast<uint8_t>(REG1_TEMP_EN | cfg.perf_mode << 5 | REG1_FAST_ODR);
    ctrl2_ = static_cast<uint8_t>(fs << 5);
    ctrl4_ = static_cast<uint8_t>(cfg.perf_mode << 2);
    lsb_ = kTeslaPerGauss / lsb_per_gauss;
    const ConfigStep steps[] = {
        {ConfigStep::expect, WHO_AM_I, kWhoAmI, kWhoAmI},
        {ConfigStep::write, CTRL_REG2, REG2_SOFT_RST, 0},
        {ConfigStep::write_verify, CTRL_REG1, ctrl1_, 0},
        {ConfigStep::write_verify, CTRL_REG2, ctrl2_, 0},
        {ConfigStep::write_verify, CTRL_REG4, ctrl4_, 0},
        {ConfigStep::write_verify, CTRL_REG5, REG5_BDU, 0},
        {ConfigStep::write_verify, CTRL_REG3, 0x00, 0},  // MD = 00 continuous
    };
    return set_steps(steps, sizeof steps / sizeof steps[0]);
}

bool Lis3mdl::probe()
{
    uint8_t id = 0;
    return read(WHO_AM_I, &id, 1) == hal::I2cStatus::ok && id == kWhoAmI;
}

bool Lis3mdl::configure() { return run_all_steps() && finish(); }

bool Lis3mdl::begin()
{
    begin_attempt();
    const uint32_t now = hal::micros();
    return begin_result(configure(), now);
}

void Lis3mdl::reset() { set_offline(hal::micros() - timing_.retry_us); }

bool Lis3mdl::update()
{
    if (!online()) {  // re-probe / re-configure one step per call
        const uint32_t t = hal::micros();
        if (offline_step(t)) begin_result(finish(), t);
        evaluate(hal::micros());
        return false;
    }
    uint8_t b[7];
    bool fresh = false;
    if (read(STATUS_REG | AUTO_INC, b, sizeof b) == hal::I2cStatus::ok && (b[0] & STATUS_ZYXDA)) {
        uint8_t t[2];
        const bool tok = read(TEMP_OUT_L | AUTO_INC, t, 2) == hal::I2cStatus::ok;
        const uint32_t now = hal::micros();
        bool sat = false;
        for (int i = 0; i < 3; ++i) {
            const int16_t r = le16(&b[1 + 2 * i]);
            sat = sat || r == INT16_MAX || r == INT16_MIN;
            sample_.field[i] = r * lsb_;
        }
        if (tok) sample_.temp_c = le16(t) / 8.0 + 25.0;
        sample_.saturated = sat;
        sample_.t_us = now;
        sample_taken(now);
        fresh = true;
    }
    evaluate(hal::micros());
    return fresh;
}

}  // namespace ah::drivers
