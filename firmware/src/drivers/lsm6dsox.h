// lsm6dsox.h — ST LSM6DSOX accelerometer + gyroscope (ST LSM6DSOX datasheet).
// Output: specific force [m/s^2] and rate [rad/s] in the chip frame, temp [degC].
#pragma once

#include "drivers/sensor_base.h"

namespace ah::drivers {

class Lsm6dsox : public ImuDriver<Lsm6dsox> {
public:
    static constexpr uint8_t kAddrSa0Low = 0x6A;
    static constexpr uint8_t kAddrSa0High = 0x6B;
    static constexpr uint8_t kWhoAmI = 0x6C;

    // ODR codes of CTRL1_XL / CTRL2_G bits 7:4: 1 = 12.5 Hz ... 8 = 1.66 kHz,
    // 9 = 3.33 kHz, 10 = 6.66 kHz.
    struct Config {
        uint8_t odr_code = 8;
        uint8_t accel_range_g = 16;    // 2, 4, 8, 16
        uint16_t gyro_range_dps = 2000;  // 125, 250, 500, 1000, 2000
        SensorTiming timing{1000, 5000, 20000};
    };

    // false when the configuration is not one the chip offers
    bool attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg);
    bool probe();      // WHO_AM_I
    // configure(): ID check, then soft reset, BDU + IF_INC, I3C off, ODR and full scales
    // Non-blocking: one 16-byte burst from STATUS_REG; true when a new sample was read.
    bool update();

private:
    Config cfg_{};
    uint8_t ctrl1_ = 0, ctrl2_ = 0;
};

}  // namespace ah::drivers
