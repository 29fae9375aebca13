// qmc5883l.h — QST QMC5883L, the magnetometer some GY-87 clones carry instead of the
// HMC5883L (QST QMC5883L datasheet). Output: field [T] in the chip frame.
#pragma once

#include "drivers/sensor_base.h"

namespace ah::drivers {

class Qmc5883l : public MagDriver<Qmc5883l> {
public:
    static constexpr uint8_t kAddr = 0x0D;
    static constexpr uint8_t kChipId = 0xFF;

    struct Config {
        uint8_t range_gauss = 2;  // 2 (12000 LSB/G) or 8 (3000 LSB/G)
        uint8_t odr_code = 3;     // CTRL1 ODR: 0 10 Hz, 1 50, 2 100, 3 200 Hz
        uint8_t osr_code = 0;     // CTRL1 OSR: 0 512 ... 3 64
        SensorTiming timing{1000, 30000, 20000};
    };

    bool attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg);
    bool probe();      // chip ID 0x0D = 0xFF
    // configure(): ID check, then soft reset, SET/RESET period, continuous mode
    bool update();     // status (DRDY), then X Y Z little-endian when ready

private:
    uint8_t ctrl1_ = 0;
};

}  // namespace ah::drivers
