// boot_report.cpp — the power-on report lines (see boot_report.h). Built with the
// MAVLink layer's bounded TextBuf: no stdio on the target.
#include "app/boot_report.h"

#include <cstring>

#include "mavlink/text.h"
#include "hal/flashmem.h"

namespace ah::app {
namespace {

AH_FLASHMEM const char *param_source(uint8_t load)
{
    switch (load) {  // mav::ParamLoadResult
    case 0: return "params loaded from EEPROM";
    case 1: return "params: defaults (no storage)";
    case 2: return "params: defaults (EEPROM read failed)";
    case 3: return "params: defaults (EEPROM blank)";
    case 4: return "params: defaults (older image version)";
    case 5: return "params: defaults (other parameter table)";
    case 6: return "params: defaults (EEPROM CRC error)";
    default: return "params: defaults";
    }
}

AH_FLASHMEM void put(char *line, const mav::TextBuf &t)
{
    const size_t n = std::strlen(t.c_str());  // <= TextBuf::kCap = kBootLineChars - 1
    std::memcpy(line, t.c_str(), n + 1);
}

// "boot: LABEL A + B" with the members of a primary/fallback pair that answered
AH_FLASHMEM void pair(char *line, const char *label, bool a, const char *an, bool b, const char *bn)
{
    mav::TextBuf t;
    t.add("boot: ").add(label).add(" ");
    if (!a && !b) t.add("NONE answered");
    if (a) t.add(an);
    if (a && b) t.add(" + ");
    if (b) t.add(bn);
    put(line, t);
}

}  // namespace

AH_FLASHMEM int boot_report(const BootFacts &f, char lines[][kBootLineChars], int max_lines)
{
    int k = 0;
    if (k < max_lines) pair(lines[k++], "IMU", f.lsm6dsox, "LSM6DSOX", f.mpu6050, "MPU6050");
    if (k < max_lines) pair(lines[k++], "mag", f.lis3mdl, "LIS3MDL", f.gy87_mag, f.gy87_mag_is_qmc ? "QMC5883L" : "HMC5883L");
    if (k < max_lines) pair(lines[k++], "baro", f.bmp388, "BMP388", f.bmp180, "BMP180");
    if (k < max_lines) {
        mav::TextBuf t;
        put(lines[k++], t.add("boot: ").add(param_source(f.param_load)));
    }
    if (k < max_lines) {
        mav::TextBuf t;
        const auto rate = [&t](uint32_t baud) {
            if (baud == 0) {
                t.add("none");
            } else {
                t.add_num(baud, 0);
            }
        };
        t.add("boot: radio ");
        rate(f.radio_baud);
        t.add(", Pi ");
        rate(f.companion_baud);
        t.add(" bit/s");
        if (f.watchdog_reset) t.add(", WDT reset");
        if (!f.setup_ok) t.add(", SETUP FAILED");
        put(lines[k++], t);
    }
    return k;
}

}  // namespace ah::app
