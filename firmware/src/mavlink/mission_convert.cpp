// mission_convert.cpp — MAVLink mission items <-> the vehicle's local frame and the
// pick-and-place description. Global positions use a local tangent plane at the
// origin (equirectangular, WGS-84 equatorial radius): the errors stay below 1 mm per
// 100 m for the few hundred metres this vehicle flies.
#include <cmath>

#include "mavlink/gcs_mission.h"
#include "mavlink/mav.h"
#include "hal/flashmem.h"

namespace ah::mav {
namespace {

constexpr double kPi = 3.14159265358979323846;  // (M_PI is not standard C++)

constexpr double kEarthRadius = 6378137.0;  // [m] WGS-84 semi-major axis
constexpr double kDegE7 = 1e-7 * kPi / 180.0;  // [rad] per degE7
constexpr uint8_t kGripperRelease = 0, kGripperGrab = 1;  // GRIPPER_ACTIONS (common.xml)

}  // namespace

AH_FLASHMEM bool frame_to_enu(const GlobalOrigin &o, uint8_t frame, int32_t x, int32_t y, float z, double enu[3])
{
    switch (frame) {
    case MAV_FRAME_LOCAL_NED:  // x north, y east, z down; x, y in m * 1e4
        enu[0] = y * 1e-4, enu[1] = x * 1e-4, enu[2] = -z;
        return true;
    case MAV_FRAME_LOCAL_ENU:
        enu[0] = x * 1e-4, enu[1] = y * 1e-4, enu[2] = z;
        return true;
    case MAV_FRAME_GLOBAL:
    case MAV_FRAME_GLOBAL_INT:
    case MAV_FRAME_GLOBAL_RELATIVE_ALT:
    case MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: {
        if (!o.valid) return false;
        const double lat0 = o.lat_e7 * kDegE7;
        enu[1] = (static_cast<double>(x) - o.lat_e7) * kDegE7 * kEarthRadius;
        enu[0] = (static_cast<double>(y) - o.lon_e7) * kDegE7 * kEarthRadius * std::cos(lat0);
        // relative altitudes are above home, which sits on the origin's level (z = 0)
        const bool relative = frame == MAV_FRAME_GLOBAL_RELATIVE_ALT || frame == MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;
        enu[2] = relative ? z : z - o.alt_mm * 1e-3;
        return true;
    }
    default:
        return false;
    }
}

AH_FLASHMEM void enu_to_global(const GlobalOrigin &o, const double enu[3], int32_t *lat_e7, int32_t *lon_e7, int32_t *alt_mm)
{
    const double lat0 = o.lat_e7 * kDegE7;
    *lat_e7 = static_cast<int32_t>(std::lround(o.lat_e7 + enu[1] / (kEarthRadius * kDegE7)));
    *lon_e7 = static_cast<int32_t>(std::lround(o.lon_e7 + enu[0] / (kEarthRadius * std::cos(lat0) * kDegE7)));
    *alt_mm = static_cast<int32_t>(std::lround(o.alt_mm + enu[2] * 1e3));
}

AH_FLASHMEM const char *mission_to_pick_place(const MissionItem *items, int n, const GlobalOrigin &o, MissionUpload *u)
{
    *u = MissionUpload();
    // the stages in order: 0 take-off (optional), 1 pallet waypoint, 2 grab, 3 place
    // waypoint, 4 release, 5 land / RTL (optional), 6 nothing more
    int stage = 0;
    // ArduPilot's convention (MAVProxy `wp load`, QGC WPL files): item 0 is home, a
    // NAV_WAYPOINT before the take-off; it is not part of the plan
    const int first = n >= 2 && items[0].command == MAV_CMD_NAV_WAYPOINT && items[1].command == MAV_CMD_NAV_TAKEOFF ? 1 : 0;
    for (int k = first; k < n; ++k) {
        const MissionItem &it = items[k];
        double p[3] = {0, 0, 0};
        const bool has_pos = frame_to_enu(o, it.frame, it.x, it.y, it.z, p);
        switch (it.command) {
        case MAV_CMD_DO_CHANGE_SPEED:
            if (it.param[1] > 0) u->desc.speed_xy = it.param[1];
            continue;
        case MAV_CMD_NAV_TAKEOFF:
            if (stage != 0) return "take-off must come first";
            stage = 1;
            continue;
        case MAV_CMD_NAV_WAYPOINT:
            if (!has_pos) return "waypoint frame";
            if (stage <= 1) {
                // pallet: the waypoint's horizontal position is the pallet's centre, its
                // altitude the empty transit height; the pallet stands on the ground
                u->desc.pallet[0] = p[0], u->desc.pallet[1] = p[1], u->desc.pallet[2] = 0;
                u->desc.cruise_alt = p[2];
                // param4 yaw: heading [deg] clockwise from north -> ENU yaw
                const float yaw = it.param[3];
                u->desc.pallet_yaw = std::isfinite(yaw) ? kPi / 2 - yaw * kPi / 180.0 : 0.0;
                stage = 2;
            } else if (stage == 3) {
                u->desc.place[0] = p[0], u->desc.place[1] = p[1], u->desc.place[2] = 0;
                u->desc.carry_alt = p[2];
                stage = 4;
            } else {
                return "waypoints must be pallet, grab, place, release";
            }
            continue;
        case MAV_CMD_DO_GRIPPER: {
            const long action = std::lround(it.param[1]);
            if (stage == 2 && action == kGripperGrab) {
                stage = 3;
            } else if (stage == 4 && action == kGripperRelease) {
                stage = 5;
            } else {
                return "gripper grab after the pallet, release after the place";
            }
            continue;
        }
        case MAV_CMD_NAV_LAND:
        case MAV_CMD_NAV_RETURN_TO_LAUNCH:
            if (stage != 5) return "land / RTL must come last";
            stage = 6;
            continue;
        default:
            return "unsupported item";
        }
    }
    if (stage < 5) return "needs pallet, grab, place, release";
    return nullptr;
}

// Index of the item the engine is working on in a given AH_MISSION_PHASE, or -1
// (idle). Pallet waypoint for the transit and the descent, grab for hooking and
// lifting, place waypoint for the carry and set-down, release, then land / RTL.
AH_FLASHMEM int mission_item_of_phase(const MissionItem *items, int n, uint8_t phase)
{
    int want = -1;  // 0 take-off, 1 pallet wp, 2 grab, 3 place wp, 4 release, 5 land
    switch (phase) {
    case AH_MISSION_PHASE_TAKEOFF: want = 0; break;
    case AH_MISSION_PHASE_FLY_TO_PALLET:
    case AH_MISSION_PHASE_DESCEND: want = 1; break;
    case AH_MISSION_PHASE_LOWER_HOOK:
    case AH_MISSION_PHASE_LIFT: want = 2; break;
    case AH_MISSION_PHASE_CARRY:
    case AH_MISSION_PHASE_PLACE: want = 3; break;
    case AH_MISSION_PHASE_RELEASE: want = 4; break;
    case AH_MISSION_PHASE_RETURN:
    case AH_MISSION_PHASE_LAND: want = 5; break;
    case AH_MISSION_PHASE_DONE: return n;
    default: return -1;
    }
    int stage = 0, last = -1;
    const int first = n >= 2 && items[0].command == MAV_CMD_NAV_WAYPOINT && items[1].command == MAV_CMD_NAV_TAKEOFF ? 1 : 0;
    for (int k = first; k < n; ++k) {
        const uint16_t c = items[k].command;
        int s = -1;
        if (c == MAV_CMD_NAV_TAKEOFF) s = 0;
        if (c == MAV_CMD_NAV_WAYPOINT) s = stage <= 1 ? 1 : 3;
        if (c == MAV_CMD_DO_GRIPPER) s = stage <= 2 ? 2 : 4;
        if (c == MAV_CMD_NAV_LAND || c == MAV_CMD_NAV_RETURN_TO_LAUNCH) s = 5;
        if (s < 0) continue;
        stage = s;
        if (s <= want) last = k;
        if (s == want) return k;
    }
    return last;
}

}  // namespace ah::mav
