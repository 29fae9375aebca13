// hmc5883l.cpp — register map and gain table from the Honeywell HMC5883L datasheet (i2cdevlib).
#include "drivers/hmc5883l.h"

#include "drivers/units.h"
#include "hal/hal.h"
#include "hal/flashmem.h"

namespace ah::drivers {
namespace {
constexpr uint8_t CONFIG_A = 0x00, CONFIG_B = 0x01, MODE = 0x02, DATA_X_MSB = 0x03, STATUS = 0x09, ID_A = 0x0A;
constexpr uint8_t STATUS_RDY = 0x01;
constexpr int16_t kOverflow = -4096;
constexpr double kLsbPerGauss[8] = {1370, 1090, 820, 660, 440, 390, 330, 230};
}  // namespace

bool Hmc5883l::attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg)
{
    attach_bus(bus, addr, cfg.timing);
    if (cfg.gain_code > 7 || cfg.rate_code > 6 || cfg.avg_code > 3) return false;
    static constexpr uint32_t kPeriodUs[7] = {1333334, 666667, 333334, 133334, 66667, 33334, 13334};
    if (timing_.stale_us < 3 * kPeriodUs[cfg.rate_code]) timing_.stale_us = 3 * kPeriodUs[cfg.rate_code];
    cra_ = static_cast<uint8_t>(cfg.avg_code << 5 | cfg.rate_code << 2);  // MS = 00 normal
    crb_ = static_cast<uint8_t>(cfg.gain_code << 5);
    lsb_ = kTeslaPerGauss / kLsbPerGauss[cfg.gain_code];
    const ConfigStep steps[] = {
        {ConfigStep::expect, ID_A, 'H', 'H'},
        {ConfigStep::expect, ID_A + 1, '4', '4'},
        {ConfigStep::expect, ID_A + 2, '3', '3'},
        {ConfigStep::write_verify, CONFIG_A, cra_, 0},
        {ConfigStep::write_verify, CONFIG_B, crb_, 0},
        {ConfigStep::write_verify, MODE, 0x00, 0},  // continuous
    };
    return set_steps(steps);
}

AH_FLASHMEM bool Hmc5883l::probe()
{
    uint8_t id[3] = {};
    return read(ID_A, id, 3) == hal::I2cStatus::ok && id[0] == 'H' && id[1] == '4' && id[2] == '3';
}

bool Hmc5883l::update()
{
    if (offline_pass()) return false;  // re-probe / re-configure one step per call
    uint8_t st = 0;
    uint8_t b[6];
    // the pointer wraps from 0x08 back to 0x03, so status is a separate read
    return take_sample(read_when_ready(STATUS, STATUS_RDY, st, DATA_X_MSB, b, sizeof b), [&] {
        const int16_t raw[3] = {be16(&b[0]), be16(&b[4]), be16(&b[2])};  // X, Y, Z from X Z Y
        bool sat = false;
        for (int i = 0; i < 3; ++i) {
            sat = sat || raw[i] == kOverflow;
            sample_.field[i] = raw[i] * lsb_;
        }
        sample_.temp_c = 0.0;
        return sat;
    });
}

}  // namespace ah::drivers
