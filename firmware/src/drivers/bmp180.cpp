// bmp180.cpp — registers, timing and the integer compensation of the Bosch BMP180
// datasheet (BST-BMP180-DS000-09, figure 4). "/ 2^n" is an arithmetic shift, "/" is
// C division, as in the datasheet's reference code.
#include "drivers/bmp180.h"

#include "hal/hal.h"
#include "hal/flashmem.h"

namespace ah::drivers {
namespace {
constexpr uint8_t CALIB_START = 0xAA, CHIP_ID = 0xD0, CTRL_MEAS = 0xF4, OUT_MSB = 0xF6;
constexpr uint8_t CMD_TEMPERATURE = 0x2E, CMD_PRESSURE = 0x34, CTRL_SCO = 0x20;
}  // namespace

Bmp180Calib bmp180_parse_calib(const uint8_t e[22])
{
    auto u = [&](int i) { return static_cast<uint16_t>(e[2 * i] << 8 | e[2 * i + 1]); };
    auto s = [&](int i) { return static_cast<int16_t>(u(i)); };
    return Bmp180Calib{s(0), s(1), s(2), u(3), u(4), u(5), s(6), s(7), s(8), s(9), s(10)};
}

static int32_t bmp180_b5(const Bmp180Calib &c, int32_t ut)
{
    const int32_t x1 = ((ut - static_cast<int32_t>(c.ac6)) * static_cast<int32_t>(c.ac5)) >> 15;
    const int32_t d = x1 + c.md;  // zero only for corrupt calibration or UT: no division by zero
    const int32_t x2 = d ? (static_cast<int32_t>(c.mc) * 2048) / d : 0;
    return x1 + x2;
}

int32_t bmp180_temperature_01c(const Bmp180Calib &c, int32_t ut) { return (bmp180_b5(c, ut) + 8) >> 4; }

int32_t bmp180_pressure_pa(const Bmp180Calib &c, int32_t ut, int32_t up, uint8_t oss)
{
    const int32_t b6 = bmp180_b5(c, ut) - 4000;
    int32_t x1 = (c.b2 * ((b6 * b6) >> 12)) >> 11;
    int32_t x2 = (c.ac2 * b6) >> 11;
    int32_t x3 = x1 + x2;
    const int32_t b3 = (((static_cast<int32_t>(c.ac1) * 4 + x3) * (1 << oss)) + 2) / 4;
    x1 = (c.ac3 * b6) >> 13;
    x2 = (c.b1 * ((b6 * b6) >> 12)) >> 16;
    x3 = ((x1 + x2) + 2) >> 2;
    const uint32_t b4 = (static_cast<uint32_t>(c.ac4) * static_cast<uint32_t>(x3 + 32768)) >> 15;
    const uint32_t b7 = (static_cast<uint32_t>(up) - static_cast<uint32_t>(b3)) * (50000u >> oss);
    if (b4 == 0) return 0;
    int32_t p = b7 < 0x80000000u ? static_cast<int32_t>((b7 * 2) / b4) : static_cast<int32_t>((b7 / b4) * 2);
    x1 = (p >> 8) * (p >> 8);
    x1 = (x1 * 3038) >> 16;
    x2 = (-7357 * p) >> 16;
    return p + ((x1 + x2 + 3791) >> 4);
}

uint32_t Bmp180::conversion_us(bool pressure, uint8_t oss)
{
    static constexpr uint32_t kPressureUs[4] = {4500, 7500, 13500, 25500};
    return pressure ? kPressureUs[oss & 3] : 4500u;
}

bool Bmp180::attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg)
{
    attach_bus(bus, addr, cfg.timing);
    cfg_ = cfg;
    if (cfg.oss > 3) return false;
    const ConfigStep steps[] = {
        {ConfigStep::expect, CHIP_ID, kChipId, kChipId},
        {ConfigStep::read_block, CALIB_START, 0, 22},  // the BMP180 has no settings: just its EEPROM
    };
    return set_steps(steps);
}

AH_FLASHMEM bool Bmp180::probe() { return probe_id(CHIP_ID, kChipId); }

bool Bmp180::finish()
{
    // an unprogrammed or absent EEPROM reads 0x0000 / 0xFFFF
    for (int i = 0; i < 11; ++i) {
        const uint16_t w = static_cast<uint16_t>(block_[2 * i] << 8 | block_[2 * i + 1]);
        if (w == 0x0000 || w == 0xFFFF) return false;
    }
    calib_ = bmp180_parse_calib(block_);
    phase_ = Phase::start_t;
    return true;
}

bool Bmp180::poll_done(uint32_t conv_us, bool &io_ok)
{
    // SCO (bit 5 of 0xF4) stays 1 while converting; the read doubles as liveness check
    uint8_t ctrl = 0;
    io_ok = read(CTRL_MEAS, &ctrl, 1) == hal::I2cStatus::ok;
    return io_ok && !(ctrl & CTRL_SCO) && hal::micros() - started_us_ >= conv_us;
}

bool Bmp180::update()
{
    if (offline_pass()) return false;  // re-probe / re-configure one step per call
    bool fresh = false;
    bool ok = true;
    switch (phase_) {
    case Phase::start_t:
        if (write(CTRL_MEAS, CMD_TEMPERATURE) == hal::I2cStatus::ok) {
            started_us_ = hal::micros();
            phase_ = Phase::wait_t;
        }
        break;
    case Phase::wait_t:
        if (poll_done(conversion_us(false, 0), ok)) {
            uint8_t b[2];
            if (read(OUT_MSB, b, 2) == hal::I2cStatus::ok) {
                ut_ = b[0] << 8 | b[1];
                phase_ = Phase::start_p;
            }
        }
        break;
    case Phase::start_p:
        if (write(CTRL_MEAS, static_cast<uint8_t>(CMD_PRESSURE + (cfg_.oss << 6))) == hal::I2cStatus::ok) {
            started_us_ = hal::micros();
            phase_ = Phase::wait_p;
        }
        break;
    case Phase::wait_p:
        if (poll_done(conversion_us(true, cfg_.oss), ok)) {
            uint8_t b[3];
            if (read(OUT_MSB, b, 3) == hal::I2cStatus::ok) {
                up_ = static_cast<int32_t>((static_cast<uint32_t>(b[0]) << 16 | b[1] << 8 | b[2]) >> (8 - cfg_.oss));
                const uint32_t now = hal::micros();
                sample_.temp_c = bmp180_temperature_01c(calib_, ut_) * 0.1;
                sample_.pressure_pa = bmp180_pressure_pa(calib_, ut_, up_, cfg_.oss);
                sample_.t_us = now;
                sample_taken(now);
                fresh = true;
                phase_ = Phase::start_t;
            }
        }
        break;
    }
    // a conversion that never finishes (device reset under us) is restarted
    if (ok && (phase_ == Phase::wait_t || phase_ == Phase::wait_p) &&
        hal::micros() - started_us_ > 4 * conversion_us(true, 3))
        phase_ = Phase::start_t;
    evaluate(hal::micros());
    return fresh;
}

}  // namespace ah::drivers
