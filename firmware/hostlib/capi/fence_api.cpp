// fence_api.cpp — see fence_api.h.
#include "fence_api.h"

#include "mavlink/fence_zones.h"

using ah::mav::FenceZone;
using ah::mav::FenceZones;

extern "C" {

int ahfence_in_polygon(const double *v, int n, double north, double east)
{
    if (n < 3 || n > FenceZones::kCapacity) return -1;
    double p[FenceZones::kCapacity][2];
    for (int k = 0; k < n; ++k) p[k][0] = v[2 * k], p[k][1] = v[2 * k + 1];
    return ah::mav::point_in_polygon(p, n, north, east) ? 1 : 0;
}

int ahfence_in_circle(double c_north, double c_east, double r, double north, double east)
{
    const double c[2] = {c_north, c_east};
    return ah::mav::point_in_circle(c, r, north, east) ? 1 : 0;
}

int ahfence_breached(const int *kind, const int *inclusion, const int *n, const double *r, int n_zones,
                     const double *v, double north, double east)
{
    FenceZones z;
    int used = 0;
    for (int k = 0; k < n_zones; ++k) {
        const int pts = kind[k] == 1 ? 1 : n[k];
        if (k >= FenceZones::kCapacity || used + pts > FenceZones::kCapacity) return -1;
        FenceZone &f = z.zone[z.n_zones++];
        f.inclusion = inclusion[k] != 0;
        f.circle = kind[k] == 1;
        if (f.circle) {
            f.c[0] = v[2 * used], f.c[1] = v[2 * used + 1], f.r = r[k];
        } else {
            f.first = static_cast<uint8_t>(z.n_v);
            f.n = static_cast<uint8_t>(pts);
            for (int j = 0; j < pts; ++j, ++z.n_v) z.v[z.n_v][0] = v[2 * (used + j)], z.v[z.n_v][1] = v[2 * (used + j) + 1];
        }
        used += pts;
    }
    return ah::mav::zones_breached(z, north, east) ? 1 : 0;
}

}  // extern "C"
