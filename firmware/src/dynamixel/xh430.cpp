// xh430.cpp — XH430 unit conversions (see xh430.h).
#include "dynamixel/xh430.h"

#include <cmath>

namespace ah::dxl::xh430 {

double torque_from_current(double current_a, double k_m, double iota)
{
    if (!(std::isfinite(current_a)) || current_a == 0.0) return 0.0;
    const double mag = k_m * std::fabs(current_a) + iota; /* eq 4.4 */
    if (mag <= 0.0) return 0.0;                           /* eq 4.5 */
    return current_a > 0.0 ? mag : -mag;
}

double current_for_torque(double torque_nm, double k_m, double iota)
{
    if (!(std::isfinite(torque_nm)) || torque_nm == 0.0 || k_m <= 0.0) return 0.0;
    const double mag = (std::fabs(torque_nm) - iota) / k_m; /* eq 4.4 solved for i */
    if (mag <= 0.0) return 0.0;
    return torque_nm > 0.0 ? mag : -mag;
}

int16_t goal_current_raw(double current_a, uint16_t limit_raw)
{
    if (!std::isfinite(current_a)) return 0;
    double units = std::round(current_a / kAmpPerUnit);
    const double lim = static_cast<double>(limit_raw > 32767 ? 32767 : limit_raw);
    if (units > lim) units = lim;
    if (units < -lim) units = -lim;
    return static_cast<int16_t>(units);
}

}  // namespace ah::dxl::xh430
