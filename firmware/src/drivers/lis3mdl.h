// lis3mdl.h — ST LIS3MDL magnetometer (ST LIS3MDL datasheet). Output: field [T] in the
// chip frame, die temperature [degC]. Address 0x1C (SA1 low) so it does not clash
// with the GY-87's HMC5883L at 0x1E.
#pragma once

#include "drivers/sensor_base.h"

namespace ah::drivers {

class Lis3mdl : public MagDriver<Lis3mdl> {
public:
    static constexpr uint8_t kAddrSa1Low = 0x1C;
    static constexpr uint8_t kAddrSa1High = 0x1E;
    static constexpr uint8_t kWhoAmI = 0x3D;

    struct Config {
        uint8_t range_gauss = 4;  // 4, 8, 12, 16
        // performance mode for X/Y and Z: 0 low-power (1000 Hz with FAST_ODR), 1 medium
        // (560 Hz), 2 high (300 Hz), 3 ultra-high (155 Hz)
        uint8_t perf_mode = 3;
        SensorTiming timing{1000, 30000, 20000};
    };

    bool attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg);
    bool probe();
    // configure(): ID check, then soft reset, FAST_ODR + perf mode, range, continuous, BDU
    bool update();     // one 7-byte burst from STATUS_REG (sub-address bit 7: auto-increment)

private:
    uint8_t ctrl1_ = 0, ctrl2_ = 0, ctrl4_ = 0;
};

}  // namespace ah::drivers
