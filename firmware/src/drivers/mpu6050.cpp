// mpu6050.cpp — register map and scales from the MPU-6000/6050 register map (i2cdevlib, Adafruit).
#include "drivers/mpu6050.h"

#include "drivers/units.h"
#include "hal/hal.h"
#include "hal/flashmem.h"

namespace ah::drivers {
namespace {
constexpr uint8_t SMPLRT_DIV = 0x19, CONFIG = 0x1A, GYRO_CONFIG = 0x1B, ACCEL_CONFIG = 0x1C,
                  INT_PIN_CFG = 0x37, INT_ENABLE = 0x38, INT_STATUS = 0x3A, USER_CTRL = 0x6A,
                  PWR_MGMT_1 = 0x6B, WHO_AM_I = 0x75;
constexpr uint8_t PWR_CLKSEL_PLL_X = 0x01;  // SLEEP = 0
constexpr uint8_t INT_PIN_BYPASS_EN = 0x02, INT_DATA_RDY_EN = 0x01, INT_STATUS_DATA_RDY = 0x01;
// AFS_SEL / FS_SEL (ACCEL_CONFIG / GYRO_CONFIG bits 4:3) and the sensitivities
constexpr FullScale kAccelScales[] = {{2, 0, kStandardGravity / 16384}, {4, 1, kStandardGravity / 8192},
                                      {8, 2, kStandardGravity / 4096}, {16, 3, kStandardGravity / 2048}};
constexpr FullScale kGyroScales[] = {{250, 0, kDegToRad / 131}, {500, 1, kDegToRad / 65.5},
                                     {1000, 2, kDegToRad / 32.8}, {2000, 3, kDegToRad / 16.4}};
}  // namespace

bool Mpu6050::attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg)
{
    attach_bus(bus, addr, cfg.timing);
    cfg_ = cfg;
    if (cfg.dlpf_cfg < 1 || cfg.dlpf_cfg > 6) return false;
    const FullScale *a = find_scale(kAccelScales, cfg.accel_range_g);
    const FullScale *g = find_scale(kGyroScales, cfg.gyro_range_dps);
    if (!a || !g) return false;
    const uint32_t period_us = 1000u * (1u + cfg.smplrt_div);  // 1 kHz internal rate (DLPF 1..6)
    if (timing_.stale_us < 3 * period_us) timing_.stale_us = 3 * period_us;
    accel_cfg_ = static_cast<uint8_t>(a->code << 3);
    gyro_cfg_ = static_cast<uint8_t>(g->code << 3);
    accel_lsb_ = a->lsb;
    gyro_lsb_ = g->lsb;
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
    return set_steps(steps);
}

AH_FLASHMEM bool Mpu6050::probe() { return probe_id(WHO_AM_I, kWhoAmI); }

bool Mpu6050::update()
{
    if (offline_pass()) return false;  // re-probe / re-configure one step per call
    // INT_STATUS, ACCEL_XOUT_H..ACCEL_ZOUT_L, TEMP_OUT_H/L, GYRO_XOUT_H..GYRO_ZOUT_L (big-endian)
    uint8_t b[15];
    return take_sample(read_burst_when_ready(INT_STATUS, INT_STATUS_DATA_RDY, b, sizeof b), [&] {
        const bool sat_a = axes16(&b[1], true, accel_lsb_, sample_.accel);
        sample_.temp_c = be16(&b[7]) / 340.0 + 36.53;
        return axes16(&b[9], true, gyro_lsb_, sample_.gyro) || sat_a;
    });
}

}  // namespace ah::drivers
