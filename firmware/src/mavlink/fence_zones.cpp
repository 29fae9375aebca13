// fence_zones.cpp — see fence_zones.h.
#include "mavlink/fence_zones.h"

#include <cmath>

namespace ah::mav {

bool point_in_polygon(const double (*v)[2], int n, double north, double east)
{
    bool inside = false;
    for (int i = 0, j = n - 1; i < n; j = i++) {
        const double ni = v[i][0], ei = v[i][1], nj = v[j][0], ej = v[j][1];
        // the edge straddles the point's northing, and meets it east of the point
        if ((ni > north) != (nj > north) && east < ei + (north - ni) * (ej - ei) / (nj - ni)) inside = !inside;
    }
    return inside;
}

bool point_in_circle(const double c[2], double r, double north, double east)
{
    return std::hypot(north - c[0], east - c[1]) <= r;
}

bool zones_breached(const FenceZones &z, double north, double east)
{
    if (z.n_zones == 0) return false;
    if (!std::isfinite(north) || !std::isfinite(east)) return true;
    bool any_inclusion = false, in_inclusion = false;
    for (int k = 0; k < z.n_zones; ++k) {
        const FenceZone &f = z.zone[k];
        const bool in = f.circle ? point_in_circle(f.c, f.r, north, east)
                                 : point_in_polygon(z.v + f.first, f.n, north, east);
        if (!f.inclusion && in) return true;
        any_inclusion = any_inclusion || f.inclusion;
        in_inclusion = in_inclusion || (f.inclusion && in);
    }
    return any_inclusion && !in_inclusion;
}

}  // namespace ah::mav
