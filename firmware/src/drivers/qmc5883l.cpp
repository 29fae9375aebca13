// qmc5883l.cpp — register map of the QST QMC5883L datasheet (as ArduPilot and i2cdevlib STM32 use it).
#include "drivers/qmc5883l.h"

#include "drivers/units.h"
#include "hal/hal.h"
#include "hal/flashmem.h"

namespace ah::drivers {
namespace {
constexpr uint8_t DATA_X_LSB = 0x00, STATUS = 0x06, CTRL1 = 0x09, CTRL2 = 0x0A, SET_RESET = 0x0B, CHIP_ID = 0x0D;
constexpr uint8_t CTRL2_SOFT_RST = 0x80, MODE_CONTINUOUS = 0x01;
constexpr uint8_t STATUS_DRDY = 0x01, STATUS_OVL = 0x02;
}  // namespace

bool Qmc5883l::attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg)
{
    attach_bus(bus, addr, cfg.timing);
    if (cfg.odr_code > 3 || cfg.osr_code > 3) return false;
    // RNG (CTRL1 bits 5:4) and the sensitivities [LSB/gauss]
    static constexpr FullScale kScales[] = {{2, 0, kTeslaPerGauss / 12000}, {8, 1, kTeslaPerGauss / 3000}};
    const FullScale *rng = find_scale(kScales, cfg.range_gauss);
    if (!rng) return false;
    static constexpr uint32_t kPeriodUs[4] = {100000, 20000, 10000, 5000};
    if (timing_.stale_us < 3 * kPeriodUs[cfg.odr_code]) timing_.stale_us = 3 * kPeriodUs[cfg.odr_code];
    ctrl1_ = static_cast<uint8_t>(cfg.osr_code << 6 | rng->code << 4 | cfg.odr_code << 2 | MODE_CONTINUOUS);
    lsb_ = rng->lsb;
    const ConfigStep steps[] = {
        {ConfigStep::expect, CHIP_ID, kChipId, kChipId},
        {ConfigStep::write, CTRL2, CTRL2_SOFT_RST, 0},
        {ConfigStep::write_verify, SET_RESET, 0x01, 0},
        {ConfigStep::write_verify, CTRL1, ctrl1_, 0},
    };
    return set_steps(steps);
}

AH_FLASHMEM bool Qmc5883l::probe() { return probe_id(CHIP_ID, kChipId); }

bool Qmc5883l::update()
{
    if (offline_pass()) return false;  // re-probe / re-configure one step per call
    uint8_t st = 0;
    uint8_t b[6];
    // status first: reading the data registers clears DRDY
    return take_sample(read_when_ready(STATUS, STATUS_DRDY, st, DATA_X_LSB, b, sizeof b), [&] {
        (void)axes16(b, false, lsb_, sample_.field);  // saturation: the chip's OVL flag
        sample_.temp_c = 0.0;
        return (st & STATUS_OVL) != 0;
    });
}

}  // namespace ah::drivers
