// bmp180.h — Bosch BMP180 barometer on the GY-87 (Bosch BMP180 datasheet). Conversions
// run as a state machine over successive update() calls (temperature, then
// pressure), never a blocking delay; datasheet integer compensation.
// Output: pressure [Pa] (1 Pa steps), temperature [degC] (0.1 degC steps).
#pragma once

#include "drivers/sensor_base.h"

namespace ah::drivers {

struct Bmp180Calib {
    int16_t ac1, ac2, ac3;
    uint16_t ac4, ac5, ac6;
    int16_t b1, b2, mb, mc, md;
};

Bmp180Calib bmp180_parse_calib(const uint8_t eeprom[22]);  // 11 words MSB first from 0xAA
// Datasheet integer compensation: temperature in 0.1 degC, pressure in Pa.
int32_t bmp180_temperature_01c(const Bmp180Calib &c, int32_t ut);
int32_t bmp180_pressure_pa(const Bmp180Calib &c, int32_t ut, int32_t up, uint8_t oss);

class Bmp180 : public BaroDriver<Bmp180, Bmp180Calib> {
public:
    static constexpr uint8_t kAddr = 0x77;
    static constexpr uint8_t kChipId = 0x55;

    struct Config {
        uint8_t oss = 3;  // oversampling 0..3
        SensorTiming timing{1000, 100000, 50000};
    };

    bool attach(hal::I2cBus &bus, uint8_t addr, const Config &cfg);
    bool probe();
    // configure(): ID check, then read the calibration EEPROM (the BMP180 has no other settings)
    bool update();     // one step: start T / poll / read T, start p / poll / read p + compensate

    int32_t raw_ut() const { return ut_; }
    int32_t raw_up() const { return up_; }
    static uint32_t conversion_us(bool pressure, uint8_t oss);  // datasheet maximum times

private:
    friend class SensorDriver<Bmp180, BaroSample>;
    bool finish();  // parse the calibration read by the last configuration step
    enum class Phase : uint8_t { start_t, wait_t, start_p, wait_p };
    bool poll_done(uint32_t conv_us, bool &io_ok);
    Config cfg_{};
    Phase phase_ = Phase::start_t;
    int32_t ut_ = 0, up_ = 0;
};

}  // namespace ah::drivers
