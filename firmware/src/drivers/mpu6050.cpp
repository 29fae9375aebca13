// mpu6050.cpp — register map and scales from the MPU-6000/6050 register map (i2cdevlib, Adafruit).
#include "drivers/mpu6050.h"

#include "drivers/units.h"
#include "hal/hal.h"

namespace ah::drivers {
namespace {
constexpr uint8_t SMPLRT_DIV = 0x19, CONFIG = 0x1A, GYRO_CONFIG = 0x1B, ACCEL_CONFIG = 0x1C,
                  INT_PIN_CFG = 0x37, INT_ENABLE = 0x38, INT_STATUS = 0x3A, USER_CTRL = 0x6A,
                  PWR_MGMT_1 = 0x6B, WHO_AM_I = 0x75;
constexpr uint8_t PWR_CLKSEL_PLL_X = 0x01;  // SLEEP = 0
constexpr uint8_t INT_PIN_BYPASS_EN = 0x02, INT_DATA_RDY_EN = 0x01, INT_STATUS_DATA_RDY = 0x01;
}  // namespace

bool Mpu6050::attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg)
{
    attach_bus(bus, addr, cfg.timing);
    cfg_ = cfg;
    if (cfg.dlpf_cfg < 1 || cfg.dlpf_cfg > 6) return false;
    uint8_t afs = 0;
    double lsb_per_g = 0;
    switch (cfg.accel_range_g) {
    case 2: afs = 0; lsb_per_g = 16384; break;
    case 4: afs = 1; lsb_per_g = 8192; break;
    case 8: afs = 2; lsb_per_g = 4096; break;
    case 16: afs = 3; lsb_per_g = 2048; break;
    default: return false;
    }
    uint8_t fs = 0;
    double lsb_per_dps = 0;
    switch (cfg.gyro_range_dps) {
    case 250: fs = 0; lsb_per_dps = 131; break;
    case 500: fs = 1; lsb_per_dps = 65.5; break;
    case 1000: fs = 2; lsb_per_dps = 32.8; break;
    case 2000: fs = 3; lsb_per_dps = 16.4; break;
    default: return false;
    }
    const uint32_t period_us = 1000u * (1u + cfg.smplrt_div);  // 1 kHz internal rate (DLPF 1..6)
    if (timing_.stale_us < 3 * period_us) timing_.stale_us = 3 * period_us;
    accel_cfg_ = static_cast<uint8_t>(afs << 3);
    gyro_cfg_ = static_cast<uint8_t>(fs << 3);
    accel_lsb_ = kStandardGravity / lsb_per_g;
    gyro_lsb_ = kDegToRad / lsb_per_dps;
    // No DEVICE_RESET: it needs a ~50-100 ms wait; every register used is written instead.
    const ConfigStep steps[] = {
        {ConfigStep::expect, WHO_AM_I, kWhoAmI, kWhoAmI},
        {ConfigStep::write_verify, PWR_MGMT_1, PWR_CLKSEL_PLL_X, 0},
        {ConfigStep::write_verify, SMPLRT_DIV, cfg.smplrt_div, 0},
        {ConfigStep::write_verify, CONFIG, cfg.dlpf_cfg, 0},
        {ConfigStep::write_verify, GYRO_CONFIG, gyro_cfg_, 0},
        {ConfigStep::write_verify, ACCEL_CONFIG, accel_cfg_, 0},
        {ConfigStep::write_verify, USER_CTRL, 0x00, 0},  // I2C_MST_EN = 0
        {ConfigStep::write_verify, INT_PIN_CFG, static_cast<uint8_t>(cfg.bypass ? INT_PIN_BYPASS_EN : 0x00), 0},
        {ConfigStep::write_verify, INT_ENABLE, INT_DATA_RDY_EN, 0},
    };
    return set_steps(steps, sizeof steps / sizeof steps[0]);
}

bool Mpu6050::probe()
{
    uint8_t id = 0;
    return read(WHO_AM_I, &id, 1) == hal::I2cStatus::ok && id == kWhoAmI;
}

bool Mpu6050::configure() { return run_all_steps() && finish(); }

bool Mpu6050::begin()
{
    begin_attempt();
    const uint32_t now = hal::micros();
    return begin_result(configure(), now);
}

void Mpu6050::reset() { set_offline(hal::micros() - timing_.retry_us); }

bool Mpu6050::update()
{
    if (!online()) {  // re-probe / re-configure one step per call
        const uint32_t t = hal::micros();
        if (offline_step(t)) begin_result(finish(), t);
        evaluate(hal::micros());
        return false;
    }
    // INT_STATUS, ACCEL_XOUT_H..ACCEL_ZOUT_L, TEMP_OUT_H/L, GYRO_XOUT_H..GYRO_ZOUT_L (big-endian)
    uint8_t b[15];
    const bool ok = read(INT_STATUS, b, sizeof b) == hal::I2cStatus::ok;
    const uint32_t now = hal::micros();
    bool fresh = false;
    if (ok && (b[0] & INT_STATUS_DATA_RDY)) {
        bool sat = false;
        for (int i = 0; i < 3; ++i) {
            const int16_t a = be16(&b[1 + 2 * i]);
            const int16_t g = be16(&b[9 + 2 * i]);
            sat = sat || a == INT16_MAX || a == INT16_MIN || g == INT16_MAX || g == INT16_MIN;
            sample_.accel[i] = a * accel_lsb_;
            sample_.gyro[i] = g * gyro_lsb_;
        }
        sample_.temp_c = be16(&b[7]) / 340.0 + 36.53;
        sample_.t_us = now;
        sample_.saturated = sat;
        sample_taken(now);
        fresh = true;
    }
    evaluate(now);
    return fresh;
}

}  // namespace ah::drivers
