// gcs_mission.h — the standard mission protocol's store (mavlink.io
// services/mission.md): the mission items a ground station uploaded, the transfer in
// progress, and the conversion of a pick-and-place plan made of standard items into
// the mission engine's description. Plain data, no heap.
#pragma once

#include <cstdint>

#include "mavlink/fence_zones.h"
#include "mavlink/vehicle_io.h"

namespace ah::mav {

struct MissionItem {
    float param[4] = {0, 0, 0, 0};
    int32_t x = 0, y = 0;      // degE7 in global frames, m * 1e4 in local ones (MISSION_ITEM_INT)
    float z = 0;
    uint16_t command = 0;
    uint8_t frame = 0;
    uint8_t autocontinue = 1;
};

struct MissionTransfer {
    bool active = false;
    int link = -1;
    uint8_t sysid = 0, compid = 0;  // the uploading ground station
    uint16_t count = 0, next = 0;   // items announced, next one requested
    uint32_t last_us = 0;           // last request sent (re-sent after kRetryUs)
    uint8_t retries = 0;
    uint8_t type = 0;               // MAV_MISSION_TYPE being uploaded
    uint8_t poly_n = 0, poly_left = 0;  // fence: the polygon being received, its vertices still due
    uint16_t poly_cmd = 0;
};

struct MissionStore {
    static constexpr int kCapacity = 16;      // items of type MISSION
    static constexpr int kRallyCapacity = 4;  // rally points (RTL goes to the nearest of home and these)
    static constexpr int kFenceCapacity = FenceZones::kCapacity;  // fence vertices + circles
    MissionItem items[kCapacity];
    uint16_t count = 0;
    MissionItem rally[kRallyCapacity];
    uint16_t rally_count = 0;
    MissionItem fence[kFenceCapacity];  // as uploaded (downloaded back as sent)
    uint16_t fence_count = 0;
    FenceZones fence_zones;             // the same in the local frame: what the geofence judges
    uint16_t current = 0;           // MISSION_CURRENT.seq
    uint32_t id = 0;                // mission_id of MISSION_ACK / MISSION_COUNT (changes on upload)
    MissionItem staging[kCapacity];
    MissionTransfer up;
    int reached_sent = -1;          // last MISSION_ITEM_REACHED
};

// Origin of the local frame: where ENU (0, 0, 0) is on the WGS-84 ellipsoid.
struct GlobalOrigin {
    bool valid = false;
    int32_t lat_e7 = 0, lon_e7 = 0;
    int32_t alt_mm = 0;             // AMSL
};

// Local ENU [m] of a position given in a MAVLink frame (x, y as MISSION_ITEM_INT);
// false for frames the vehicle cannot fly (terrain) or global ones without origin.
bool frame_to_enu(const GlobalOrigin &o, uint8_t frame, int32_t x, int32_t y, float z, double enu[3]);
void enu_to_global(const GlobalOrigin &o, const double enu[3], int32_t *lat_e7, int32_t *lon_e7, int32_t *alt_mm);

// A fence item (gcs_fence.cpp): the MAV_MISSION_RESULT it earns, following the polygon
// in progress in up; seq its index. And the accepted items as zones in the local frame.
uint8_t fence_check_item(const MissionItem &it, uint16_t seq, MissionTransfer &up, const GlobalOrigin &o, bool x_nan,
                         bool y_nan);
void fence_zones_from_items(const MissionItem *items, int n, const GlobalOrigin &o, FenceZones *z);

// The mission as pick-and-place: [NAV_TAKEOFF] NAV_WAYPOINT(pallet) DO_GRIPPER(grab)
// NAV_WAYPOINT(place) DO_GRIPPER(release) [NAV_LAND | NAV_RETURN_TO_LAUNCH], with
// DO_CHANGE_SPEED anywhere. Returns nullptr and fills *u, or the reason it cannot.
const char *mission_to_pick_place(const MissionItem *items, int n, const GlobalOrigin &o, MissionUpload *u);
// The item the engine works on in an AH_MISSION_PHASE: index, n when done, -1 idle.
int mission_item_of_phase(const MissionItem *items, int n, uint8_t phase);

}  // namespace ah::mav
