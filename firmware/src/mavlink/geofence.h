// geofence.h — the geofence and setpoint limits, pure (PX4 GF_MAX_HOR_DIST /
// GF_MAX_VER_DIST, MPC_XY_VEL_MAX): a cylinder around home of radius max_dist and
// height max_alt, and a ceiling on a commanded setpoint's speed. 0 turns a limit off.
#pragma once

#include "mavlink/fence_zones.h"
#include "mavlink/text.h"

namespace ah::mav {

struct FenceConfig {
    double max_dist = 0;   // [m] horizontal distance from home
    double max_alt = 0;    // [m] height above home
    double max_speed = 0;  // [m/s] speed of a commanded setpoint
    const FenceZones *zones = nullptr;  // uploaded inclusion / exclusion zones (local NED), if any
};

// true when pos (ENU) lies outside the fence around home (ENU) or the uploaded zones
bool fence_breached(const FenceConfig &f, const double home[3], const double pos[3]);

// nullptr when an offboard setpoint may be flown; otherwise false and the reason in
// why ("Setpoint refused: 1000000 m > GF_MAX_DIST 20"). Fields the type mask
// ignores are not judged (has_pos / has_vel).
bool fence_allows_setpoint(const FenceConfig &f, const double home[3], const double pos[3], bool has_pos,
                           const double vel[3], bool has_vel, TextBuf &why);

}  // namespace ah::mav
