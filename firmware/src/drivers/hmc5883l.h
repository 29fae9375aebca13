// hmc5883l.h — Honeywell HMC5883L magnetometer on the GY-87 aux bus (reached through
// the MPU6050 bypass), Honeywell HMC5883L datasheet. Output: field [T] in the chip frame.
#pragma once

#include "drivers/sensor_base.h"

namespace ah::drivers {

class Hmc5883l : public MagDriver<Hmc5883l> {
public:
    static constexpr uint8_t kAddr = 0x1E;

    struct Config {
        uint8_t gain_code = 1;  // Config B GN: 0..7 (1 = +-1.3 Ga, 1090 LSB/G)
        uint8_t rate_code = 6;  // Config A DO: 6 = 75 Hz
        uint8_t avg_code = 0;   // Config A MA: 0 = 1 sample (no averaging lag)
        SensorTiming timing{1000, 50000, 20000};
    };

    bool attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg);
    bool probe();      // identification A/B/C = 'H' '4' '3'
    // configure(): ID check, then Config A/B, continuous mode
    // status (RDY), then the 6 data bytes X Z Y (big-endian) when ready
    bool update();

private:
    uint8_t cra_ = 0, crb_ = 0;
};

}  // namespace ah::drivers
