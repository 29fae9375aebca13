// lis3mdl.cpp — register map and sensitivities from the ST LIS3MDL datasheet (ST lis3mdl_reg.h).
#include "drivers/lis3mdl.h"

#include "drivers/units.h"
#include "hal/hal.h"
#include "hal/flashmem.h"

namespace ah::drivers {
namespace {
constexpr uint8_t WHO_AM_I = 0x0F, CTRL_REG1 = 0x20, CTRL_REG2 = 0x21, CTRL_REG3 = 0x22, CTRL_REG4 = 0x23,
                  CTRL_REG5 = 0x24, STATUS_REG = 0x27, TEMP_OUT_L = 0x2E;
constexpr uint8_t AUTO_INC = 0x80;  // I2C sub-address bit 7: increment in multi-byte reads
constexpr uint8_t REG1_TEMP_EN = 0x80, REG1_FAST_ODR = 0x02, REG2_SOFT_RST = 0x04, REG5_BDU = 0x40;
constexpr uint8_t STATUS_ZYXDA = 0x08;
// FS (CTRL_REG2 bits 6:5) and the sensitivities [LSB/gauss]
constexpr FullScale kScales[] = {{4, 0, kTeslaPerGauss / 6842}, {8, 1, kTeslaPerGauss / 3421},
                                 {12, 2, kTeslaPerGauss / 2281}, {16, 3, kTeslaPerGauss / 1711}};
}  // namespace

bool Lis3mdl::attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg)
{
    attach_bus(bus, addr, cfg.timing);
    if (cfg.perf_mode > 3) return false;
    const FullScale *fs = find_scale(kScales, cfg.range_gauss);
    if (!fs) return false;
    ctrl1_ = static_cast<uint8_t>(REG1_TEMP_EN | cfg.perf_mode << 5 | REG1_FAST_ODR);
    ctrl2_ = static_cast<uint8_t>(fs->code << 5);
    ctrl4_ = static_cast<uint8_t>(cfg.perf_mode << 2);
    lsb_ = fs->lsb;
    const ConfigStep steps[] = {
        {ConfigStep::expect, WHO_AM_I, kWhoAmI, kWhoAmI},
        {ConfigStep::write, CTRL_REG2, REG2_SOFT_RST, 0},
        {ConfigStep::write_verify, CTRL_REG1, ctrl1_, 0},
        {ConfigStep::write_verify, CTRL_REG2, ctrl2_, 0},
        {ConfigStep::write_verify, CTRL_REG4, ctrl4_, 0},
        {ConfigStep::write_verify, CTRL_REG5, REG5_BDU, 0},
        {ConfigStep::write_verify, CTRL_REG3, 0x00, 0},  // MD = 00 continuous
    };
    return set_steps(steps);
}

AH_FLASHMEM bool Lis3mdl::probe() { return probe_id(WHO_AM_I, kWhoAmI); }

bool Lis3mdl::update()
{
    if (offline_pass()) return false;  // re-probe / re-configure one step per call
    uint8_t b[7];
    return take_sample(read_burst_when_ready(STATUS_REG | AUTO_INC, STATUS_ZYXDA, b, sizeof b), [&] {
        uint8_t t[2];
        if (read(TEMP_OUT_L | AUTO_INC, t, 2) == hal::I2cStatus::ok) sample_.temp_c = le16(t) / 8.0 + 25.0;
        return axes16(&b[1], false, lsb_, sample_.field);
    });
}

}  // namespace ah::drivers
