// fence_zones.h — the fence zones a ground station uploads (MAV_MISSION_TYPE_FENCE:
// inclusion / exclusion polygons and circles, as PX4's geofence keeps them) and whether
// a point lies inside them. Local NED [m] (north, east) about the frame's origin;
// altitude plays no part (the GF_MAX_ALT ceiling does). Plain data, pure, no heap.
#pragma once

#include <cstdint>

namespace ah::mav {

struct FenceZone {
    bool inclusion = true;
    bool circle = false;
    uint8_t first = 0, n = 0;      // polygon: its vertices FenceZones::v[first .. first + n)
    double c[2] = {0, 0}, r = 0;   // circle: centre (north, east) and radius [m]
};

struct FenceZones {
    static constexpr int kCapacity = 16;  // fence items (vertices + circles)
    FenceZone zone[kCapacity];
    int n_zones = 0;
    double v[kCapacity][2] = {};          // polygon vertices (north, east)
    int n_v = 0;
};

// Crossing number (W. R. Franklin's pnpoly): a ray towards +east crosses the
// polygon's edges an odd number of times from inside. n >= 3, either winding.
bool point_in_polygon(const double (*v)[2], int n, double north, double east);
bool point_in_circle(const double c[2], double r, double north, double east);
// true when (north, east) lies outside every inclusion zone (if there is one) or
// inside any exclusion zone; a non-finite point is a breach when any zone exists.
bool zones_breached(const FenceZones &z, double north, double east);

}  // namespace ah::mav
