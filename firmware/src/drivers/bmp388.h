// bmp388.h — Bosch BMP388 barometer (Bosch BMP388 datasheet), forced-mode conversions run
// as a state machine: start -> poll STATUS on later calls -> read + compensate.
// Bosch's floating-point compensation (double). Output: pressure [Pa], temp [degC].
#pragma once

#include "drivers/sensor_base.h"

namespace ah::drivers {

struct Bmp388Calib {
    double t1, t2, t3;
    double p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11;
};

// Parse the 21 NVM bytes 0x31..0x45 into Bosch's scaled float coefficients.
Bmp388Calib bmp388_parse_calib(const uint8_t nvm[21]);
// Bosch float compensation: ut, up are the 24-bit raw values. Clamped like the
// Bosch API (-40..85 degC, 30000..125000 Pa).
double bmp388_temperature_c(const Bmp388Calib &c, uint32_t ut);
double bmp388_pressure_pa(const Bmp388Calib &c, uint32_t up, double t_c);

class Bmp388 : public BaroDriver<Bmp388, Bmp388Calib> {
public:
    static constexpr uint8_t kAddrSdoLow = 0x76;  // 0x77 would clash with the GY-87's BMP180
    static constexpr uint8_t kAddrSdoHigh = 0x77;
    static constexpr uint8_t kChipId = 0x50;
    static constexpr uint8_t kChipIdBmp390 = 0x60;

    struct Config {
        uint8_t osr_p = 3;  // x8
        uint8_t osr_t = 0;  // x1
        uint8_t iir = 0;    // CONFIG IIR_FILTER code (0 = off)
        SensorTiming timing{1000, 100000, 50000};
    };

    bool attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg);
    bool probe();
    // configure(): ID check, then sleep, OSR, IIR, read NVM, check ERR_REG
    bool update();     // one step of the conversion state machine; true when a sample completed

    uint32_t conversion_us() const;  // Bosch's measurement-time formula
    uint32_t raw_pressure() const { return up_; }
    uint32_t raw_temperature() const { return ut_; }

private:
    friend class SensorDriver<Bmp388, BaroSample>;
    bool finish();  // parse the calibration read by the last configuration step
    enum class Phase : uint8_t { start, wait };
    Config cfg_{};
    Phase phase_ = Phase::start;
    uint32_t up_ = 0, ut_ = 0;
};

}  // namespace ah::drivers
