// cal_unit_driver.cpp — drives firmware/src/calibration (a pure unit) from text lines on
// stdin so that tests/host/identify/test_calibration_unit.py can feed it generated data
// and check the results against numpy. Built with ASan + UBSan by the test.
//   pon ENABLED WINDOW_US T_US          PowerOnGyroBias::begin
//   g GX GY GZ T_US                     PowerOnGyroBias::add  -> "closed done|moved" when a window closes
//   start JOB T_US                      PreflightCal::start (1 gyro, 2 mag, 3 level)
//   i GX GY GZ AX AY AZ T_US            PreflightCal::add_imu
//   m MX MY MZ T_US                     PreflightCal::add_mag
//   poll T_US                           PreflightCal::poll -> "finished STATE r0 r1 r2 radius why"
//   report                              "pon STATE b0 b1 b2 rejected" and "cal STATE progress coverage"
#include <cstdio>
#include <cstring>

#include "calibration/calibration.h"

using namespace ah::cal;

int main()
{
    PowerOnGyroBias pon;
    PreflightCal cal;
    cal.configure(PreflightConfig{});
    char line[256];
    while (std::fgets(line, sizeof line, stdin)) {
        double v[6];
        unsigned long t = 0;
        int a = 0;
        unsigned long w = 0;
        if (std::sscanf(line, "pon %d %lu %lu", &a, &w, &t) == 3) {
            pon.begin(a != 0, static_cast<uint32_t>(w), StillLimits{}, static_cast<uint32_t>(t));
        } else if (std::sscanf(line, "g %lf %lf %lf %lu", &v[0], &v[1], &v[2], &t) == 4) {
            if (pon.add(v, static_cast<uint32_t>(t))) std::printf("closed %s\n", pon.done() ? "done" : "moved");
        } else if (std::sscanf(line, "start %d %lu", &a, &t) == 2) {
            cal.start(static_cast<Job>(a), static_cast<uint32_t>(t));
        } else if (std::sscanf(line, "i %lf %lf %lf %lf %lf %lf %lu", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &t) == 7) {
            cal.add_imu(v, v + 3, static_cast<uint32_t>(t));
        } else if (std::sscanf(line, "m %lf %lf %lf %lu", &v[0], &v[1], &v[2], &t) == 4) {
            cal.add_mag(v, static_cast<uint32_t>(t));
        } else if (std::sscanf(line, "poll %lu", &t) == 1) {
            if (cal.poll(static_cast<uint32_t>(t))) {
                const double *r = cal.result();
                std::printf("finished %d %.12g %.12g %.12g %.12g %s\n", static_cast<int>(cal.state()), r[0], r[1], r[2],
                            cal.mag_radius(), cal.failure()[0] ? cal.failure() : "-");
            }
        } else if (std::strncmp(line, "report", 6) == 0) {
            const double *b = pon.bias();
            std::printf("pon %d %.12g %.12g %.12g %u\n", pon.done() ? 2 : (pon.pending() ? 1 : 0), b[0], b[1], b[2],
                        pon.rejected_windows());
            std::printf("cal %d %d %.6f\n", static_cast<int>(cal.state()), cal.progress_pct(), cal.coverage());
        }
    }
    return 0;
}
