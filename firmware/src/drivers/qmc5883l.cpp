// qmc5883l.cpp — register map of the QST QMC5883L datasheet (as ArduPilot and i2cdevlib STM32 use it).
#include "drivers/qmc5883l.h"

#include "drivers/units.h"
#include "hal/hal.h"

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
    uint8_t rng = 0;
    double lsb_per_gauss = 0;
    switch (cfg.range_gauss) {
    case 2: rng = 0; lsb_per_gauss = 12000; break;
    case 8: rng = 1; lsb_per_gauss = 3000; break;
    default: return false;
    }
    static constexpr uint32_t kPeriodUs[4] = {100000, 20000, 10000, 5000};
    if (timing_.stale_us < 3 * kPeriodUs[cfg.odr_code]) timing_.stale_us = 3 * kPeriodUs[cfg.odr_code];
    ctrl1_ = static_cast<uint8_t>(cfg.osr_code << 6 | rng << 4 | cfg.odr_code << 2 | MODE_CONTINUOUS);
    lsb_ = kTeslaPerGauss / lsb_per_gauss;
    const ConfigStep steps[] = {
        {ConfigStep::expect, CHIP_ID, kChipId, kChipId},
        {ConfigStep::write, CTRL2, CTRL2_SOFT_RST, 0},
        {ConfigStep::write_verify, SET_RESET, 0x01, 0},
        {ConfigStep::write_verify, CTRL1, ctrl1_, 0},
    };
    return set_steps(steps, sizeof steps / sizeof steps[0]);
}

bool Qmc5883l::probe()
{
    uint8_t id = 0;
    return read(CHIP_ID, &id, 1) == hal::I2cStatus::ok && id == kChipId;
}

bool Qmc5883l::configure() { return run_all_steps() && finish(); }

bool Qmc5883l::begin()
{
    begin_attempt();
    const uint32_t now = hal::micros();
    return begin_result(configure(), now);
}

void Qmc5883l::reset() { set_offline(hal::micros() - timing_.retry_us); }

bool Qmc5883l::update()
{
    if (!online()) {  // re-probe / re-configure one step per call
        const uint32_t t = hal::micros();
        if (offline_step(t)) begin_result(finish(), t);
        evaluate(hal::micros());
        return false;
    }
    uint8_t st = 0;
    uint8_t b[6];
    bool fresh = false;
    // status first: reading the data registers clears DRDY
    if (read(STATUS, &st, 1) == hal::I2cStatus::ok && (st & STATUS_DRDY) &&
        read(DATA_X_LSB, b, sizeof b) == hal::I2cStatus::ok) {
        const uint32_t now = hal::micros();
        for (int i = 0; i < 3; ++i) sample_.field[i] = le16(&b[2 * i]) * lsb_;
        sample_.temp_c = 0.0;
        sample_.saturated = (st & STATUS_OVL) != 0;
        sample_.t_us = now;
        sample_taken(now);
        fresh = true;
    }
    evaluate(hal::micros());
    return fresh;
}

}  // namespace ah::drivers
