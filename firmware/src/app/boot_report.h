// boot_report.h — what answered at power-on, as short lines for the USB serial
// console and the ground station (STATUSTEXT, 50 characters each): the sensors
// that were probed and configured, where the parameters came from, the line rates
// of the radio and companion links, and why the board started (a watchdog reset
// keeps the ESCs locked until a force-arm). Pure formatting: host-tested.
#pragma once

#include <cstddef>
#include <cstdint>

namespace ah::app {

struct BootFacts {
    bool lsm6dsox = false, mpu6050 = false;         // IMUs online
    bool lis3mdl = false, gy87_mag = false;          // magnetometers online
    bool gy87_mag_is_qmc = false;                    // the GY-87's clone chip (QMC5883L) was found
    bool bmp388 = false, bmp180 = false;             // barometers online
    uint8_t param_load = 0;                          // mav::ParamLoadResult
    uint32_t radio_baud = 0, companion_baud = 0;     // 0: no such link
    bool watchdog_reset = false;
    bool setup_ok = false;
};

constexpr size_t kBootLineChars = 51;  // STATUSTEXT text + NUL
constexpr int kBootLines = 5;
static_assert(kBootLineChars == 51, "a line is one STATUSTEXT (50 characters)");

// Fills up to max_lines lines; returns how many. Lines start with "boot: ".
int boot_report(const BootFacts &f, char lines[][kBootLineChars], int max_lines);

}  // namespace ah::app
