// gcs_fence.cpp — fence items of the standard mission protocol (MAV_MISSION_TYPE_FENCE,
// as PX4 takes them): MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION / _EXCLUSION (param1 =
// the polygon's vertex count, the same on each of its consecutive vertices) and
// MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION / _EXCLUSION (param1 = radius [m]); each item's
// position in a global frame (with an origin) or a local one, converted into the local
// frame the geofence judges (fence_zones.h) once the upload is complete.
#include <cmath>

#include "mavlink/gcs_mission.h"
#include "mavlink/mav.h"
#include "hal/flashmem.h"

namespace ah::mav {
namespace {

bool is_vertex(uint16_t cmd)
{
    return cmd == MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION || cmd == MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION;
}

bool is_circle(uint16_t cmd)
{
    return cmd == MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION || cmd == MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION;
}

}  // namespace

AH_FLASHMEM uint8_t fence_check_item(const MissionItem &it, uint16_t seq, MissionTransfer &up, const GlobalOrigin &o, bool x_nan,
                         bool y_nan)
{
    if (!is_vertex(it.command) && !is_circle(it.command)) return MAV_MISSION_UNSUPPORTED;
    double enu[3];
    if (it.frame == MAV_FRAME_MISSION || !frame_to_enu(o, it.frame, it.x, it.y, 0.0f, enu)) {
        return MAV_MISSION_UNSUPPORTED_FRAME;
    }
    if (x_nan) return MAV_MISSION_INVALID_PARAM5_X;
    if (y_nan) return MAV_MISSION_INVALID_PARAM6_Y;
    const float p1 = it.param[0];
    if (is_circle(it.command)) {
        if (up.poly_left != 0) return MAV_MISSION_INVALID_PARAM1;  // a polygon cut short
        return std::isfinite(p1) && p1 > 0.0f ? MAV_MISSION_ACCEPTED : MAV_MISSION_INVALID_PARAM1;
    }
    if (up.poly_left == 0) {  // the first vertex of a polygon: its count must fit what is announced
        if (!(p1 >= 3.0f && p1 <= FenceZones::kCapacity && p1 == std::floor(p1))) return MAV_MISSION_INVALID_PARAM1;
        if (seq + static_cast<int>(p1) > up.count) return MAV_MISSION_INVALID_PARAM1;
        up.poly_n = static_cast<uint8_t>(p1);
        up.poly_cmd = it.command;
        up.poly_left = static_cast<uint8_t>(up.poly_n - 1);
        return MAV_MISSION_ACCEPTED;
    }
    if (p1 != up.poly_n || it.command != up.poly_cmd) return MAV_MISSION_INVALID_PARAM1;
    --up.poly_left;
    return MAV_MISSION_ACCEPTED;
}

AH_FLASHMEM void fence_zones_from_items(const MissionItem *items, int n, const GlobalOrigin &o, FenceZones *z)
{
    *z = FenceZones();
    int left = 0;  // vertices still to come of the polygon being read
    for (int k = 0; k < n && k < FenceZones::kCapacity; ++k) {
        const MissionItem &it = items[k];
        double enu[3] = {0, 0, 0};
        (void)frame_to_enu(o, it.frame, it.x, it.y, 0.0f, enu);  // checked on upload
        const double north = enu[1], east = enu[0];
        if (is_circle(it.command)) {
            FenceZone &f = z->zone[z->n_zones++];
            f.circle = true;
            f.inclusion = it.command == MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION;
            f.c[0] = north, f.c[1] = east, f.r = it.param[0];
            continue;
        }
        if (left == 0) {
            FenceZone &f = z->zone[z->n_zones++];
            f.inclusion = it.command == MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION;
            f.first = static_cast<uint8_t>(z->n_v);
            left = static_cast<int>(it.param[0]);
        }
        z->v[z->n_v][0] = north, z->v[z->n_v][1] = east;
        ++z->n_v;
        ++z->zone[z->n_zones - 1].n;
        --left;
    }
}

}  // namespace ah::mav
