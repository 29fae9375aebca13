// mpu6050.h — InvenSense MPU6050 (GY-87) accelerometer + gyroscope (MPU-6000/6050 register map).
// Output: specific force [m/s^2], rate [rad/s] in the chip frame, temp [degC].
// configure() also opens the I2C bypass so the GY-87's magnetometer (HMC5883L at
// 0x1E or a QMC5883L at 0x0D) sits directly on the host bus.
#pragma once

#include "drivers/sensor_base.h"

namespace ah::drivers {

class Mpu6050 : public ImuDriver<Mpu6050> {
public:
    static constexpr uint8_t kAddrAd0Low = 0x68;
    static constexpr uint8_t kAddrAd0High = 0x69;
    static constexpr uint8_t kWhoAmI = 0x68;

    struct Config {
        uint8_t accel_range_g = 16;      // 2, 4, 8, 16
        uint16_t gyro_range_dps = 2000;  // 250, 500, 1000, 2000
        uint8_t dlpf_cfg = 1;            // 1..6: 1 kHz internal rate (register map, CONFIG DLPF_CFG)
        uint8_t smplrt_div = 0;          // sample rate = 1 kHz / (1 + div)
        bool bypass = true;              // expose the aux-bus magnetometer
        SensorTiming timing{1000, 5000, 20000};
    };

    bool attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg);
    bool probe();
    // configure(): ID check, then wake (PLL X gyro), rate, DLPF, ranges, data-ready flag, bypass
    bool update();     // one 15-byte burst from INT_STATUS (DATA_RDY) through GYRO_ZOUT_L

private:
    Config cfg_{};
    uint8_t accel_cfg_ = 0, gyro_cfg_ = 0;
};

}  // namespace ah::drivers
