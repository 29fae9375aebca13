// geofence.cpp — see geofence.h.
#include "mavlink/geofence.h"

#include <cmath>

namespace ah::mav {

bool fence_breached(const FenceConfig &f, const double home[3], const double pos[3])
{
    const double d = std::hypot(pos[0] - home[0], pos[1] - home[1]);
    if (f.max_dist > 0 && !(d <= f.max_dist)) return true;  // NaN counts as outside
    if (f.max_alt > 0 && !(pos[2] - home[2] <= f.max_alt)) return true;
    return f.zones != nullptr && zones_breached(*f.zones, pos[1], pos[0]);  // ENU -> (north, east)
}

bool fence_allows_setpoint(const FenceConfig &f, const double home[3], const double pos[3], bool has_pos,
                           const double vel[3], bool has_vel, TextBuf &why)
{
    if (has_pos) {
        const double d = std::hypot(pos[0] - home[0], pos[1] - home[1]);
        if (f.max_dist > 0 && !(d <= f.max_dist)) {
            why.add("Setpoint refused: ").add_num(d, 0).add(" m > GF_MAX_DIST ").add_num(f.max_dist, 0);
            return false;
        }
        if (f.max_alt > 0 && !(pos[2] - home[2] <= f.max_alt)) {
            why.add("Setpoint refused: ").add_num(pos[2] - home[2], 1).add(" m up > GF_MAX_ALT ").add_num(f.max_alt, 1);
            return false;
        }
        if (f.zones != nullptr && zones_breached(*f.zones, pos[1], pos[0])) {
            why.add("Setpoint refused: outside the uploaded fence");
            return false;
        }
    }
    if (has_vel) {
        const double v = std::sqrt(vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2]);
        if (f.max_speed > 0 && !(v <= f.max_speed)) {
            why.add("Setpoint refused: ").add_num(v, 1).add(" m/s > GF_MAX_SPEED ").add_num(f.max_speed, 1);
            return false;
        }
    }
    return true;
}

}  // namespace ah::mav
