// bmp388.cpp — registers, NVM layout and float compensation from the Bosch BMP388 datasheet
// (Bosch BMP3_SensorAPI bmp3.c parse_calib_data / compensate_*).
#include "drivers/bmp388.h"

#include "hal/hal.h"
#include "hal/flashmem.h"

namespace ah::drivers {
namespace {
constexpr uint8_t CHIP_ID = 0x00, ERR_REG = 0x02, STATUS = 0x03, DATA_0 = 0x04, PWR_CTRL = 0x1B, OSR = 0x1C,
                  ODR = 0x1D, CONFIG = 0x1F, NVM_START = 0x31;
constexpr uint8_t PWR_PRESS_EN = 0x01, PWR_TEMP_EN = 0x02, PWR_MODE_FORCED = 0x10;
constexpr uint8_t STATUS_DRDY_PRESS = 0x20, STATUS_DRDY_TEMP = 0x40;
constexpr int kNvmLen = 21;

double pow2(int e)  // exact power of two, no libm
{
    double r = 1.0;
    if (e >= 0)
        for (int i = 0; i < e; ++i) r *= 2.0;
    else
        for (int i = 0; i < -e; ++i) r *= 0.5;
    return r;
}
uint16_t u16le(const uint8_t *p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
int16_t s16le(const uint8_t *p) { return static_cast<int16_t>(u16le(p)); }
int8_t s8(uint8_t v) { return static_cast<int8_t>(v); }
}  // namespace

AH_FLASHMEM Bmp388Calib bmp388_parse_calib(const uint8_t n[21])
{
    Bmp388Calib c{};
    c.t1 = u16le(&n[0]) / pow2(-8);
    c.t2 = u16le(&n[2]) / pow2(30);
    c.t3 = s8(n[4]) / pow2(48);
    c.p1 = (s16le(&n[5]) - 16384.0) / pow2(20);
    c.p2 = (s16le(&n[7]) - 16384.0) / pow2(29);
    c.p3 = s8(n[9]) / pow2(32);
    c.p4 = s8(n[10]) / pow2(37);
    c.p5 = u16le(&n[11]) / pow2(-3);
    c.p6 = u16le(&n[13]) / pow2(6);
    c.p7 = s8(n[15]) / pow2(8);
    c.p8 = s8(n[16]) / pow2(15);
    c.p9 = s16le(&n[17]) / pow2(48);
    c.p10 = s8(n[19]) / pow2(48);
    c.p11 = s8(n[20]) / pow2(65);
    return c;
}

double bmp388_temperature_c(const Bmp388Calib &c, uint32_t ut)
{
    const double pd1 = static_cast<double>(ut) - c.t1;
    const double pd2 = pd1 * c.t2;
    double t = pd2 + pd1 * pd1 * c.t3;
    if (t < -40.0) t = -40.0;
    if (t > 85.0) t = 85.0;
    return t;
}

double bmp388_pressure_pa(const Bmp388Calib &c, uint32_t up_raw, double t)
{
    const double up = static_cast<double>(up_raw);
    const double t2 = t * t, t3 = t2 * t;
    const double out1 = c.p5 + c.p6 * t + c.p7 * t2 + c.p8 * t3;
    const double out2 = up * (c.p1 + c.p2 * t + c.p3 * t2 + c.p4 * t3);
    const double up2 = up * up;
    const double out3 = up2 * (c.p9 + c.p10 * t) + up2 * up * c.p11;
    double p = out1 + out2 + out3;
    if (p < 30000.0) p = 30000.0;
    if (p > 125000.0) p = 125000.0;
    return p;
}

AH_FLASHMEM bool Bmp388::attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg)
{
    attach_bus(bus, addr, cfg.timing);
    cfg_ = cfg;
    if (cfg.osr_p > 5 || cfg.osr_t > 5 || cfg.iir > 7) return false;
    const ConfigStep steps[] = {
        {ConfigStep::expect, CHIP_ID, kChipId, kChipIdBmp390},
        {ConfigStep::write_verify, PWR_CTRL, 0x00, 0},  // sleep while configuring
        {ConfigStep::write_verify, OSR, static_cast<uint8_t>(cfg.osr_t << 3 | cfg.osr_p), 0},
        {ConfigStep::write_verify, ODR, 0x00, 0},
        {ConfigStep::write_verify, CONFIG, static_cast<uint8_t>(cfg.iir << 1), 0},
        {ConfigStep::expect_masked, ERR_REG, 0x00, 0x07},  // no FATAL / CMD / CONF error
        {ConfigStep::read_block, NVM_START, 0, kNvmLen},   // calibration last: finish() parses it
    };
    return set_steps(steps);
}

uint32_t Bmp388::conversion_us() const
{
    // Bosch API: 234 + PRESS_EN (392 + 2^osr_p 2000) + TEMP_EN (313 + 2^osr_t 2000)
    return 234u + 392u + (2000u << cfg_.osr_p) + 313u + (2000u << cfg_.osr_t);
}

AH_FLASHMEM bool Bmp388::probe()
{
    uint8_t id = 0;
    return read(CHIP_ID, &id, 1) == hal::I2cStatus::ok && (id == kChipId || id == kChipIdBmp390);
}

AH_FLASHMEM bool Bmp388::finish()
{
    calib_ = bmp388_parse_calib(block_);
    phase_ = Phase::start;
    return true;
}

bool Bmp388::update()
{
    if (offline_pass()) return false;  // re-probe / re-configure one step per call
    bool fresh = false;
    if (phase_ == Phase::start) {
        if (write(PWR_CTRL, PWR_PRESS_EN | PWR_TEMP_EN | PWR_MODE_FORCED) == hal::I2cStatus::ok) {
            started_us_ = hal::micros();
            phase_ = Phase::wait;
        }
    } else {
        // poll STATUS on every call (also the liveness check); collect once both are ready
        uint8_t st = 0;
        if (read(STATUS, &st, 1) == hal::I2cStatus::ok) {
            const bool ready = (st & (STATUS_DRDY_PRESS | STATUS_DRDY_TEMP)) == (STATUS_DRDY_PRESS | STATUS_DRDY_TEMP);
            const bool overdue = hal::micros() - started_us_ > 2 * conversion_us() + 10000u;
            uint8_t b[6];
            if (ready && read(DATA_0, b, sizeof b) == hal::I2cStatus::ok) {
                up_ = static_cast<uint32_t>(b[0] | b[1] << 8 | b[2] << 16);
                ut_ = static_cast<uint32_t>(b[3] | b[4] << 8 | b[5] << 16);
                const uint32_t now = hal::micros();
                sample_.temp_c = bmp388_temperature_c(calib_, ut_);
                sample_.pressure_pa = bmp388_pressure_pa(calib_, up_, sample_.temp_c);
                sample_.t_us = now;
                sample_taken(now);
                fresh = true;
                phase_ = Phase::start;
            } else if (overdue) {
                phase_ = Phase::start;  // the conversion got lost (device reset): start again
            }
        }
    }
    evaluate(hal::micros());
    return fresh;
}

}  // namespace ah::drivers
