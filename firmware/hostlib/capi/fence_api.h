/* fence_api.h — extern "C" surface of the fence zones' geometry (firmware/src/mavlink
 * fence_zones.h) in the firmware host library (libah_fw.so), for tests against
 * hand-computed cases. Python reads this header itself (aerohook.fw.fwlib.header_cdef):
 * keep it plain C (no macros, no inline functions). Points are (north, east) [m]. */
#pragma once

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* 1 when (north, east) lies inside the polygon of n vertices v[2 * k], v[2 * k + 1]. */
int ahfence_in_polygon(const double *v, int n, double north, double east);
int ahfence_in_circle(double c_north, double c_east, double r, double north, double east);
/* Zones: kind[k] 0 = polygon, 1 = circle; inclusion[k] 1 / 0; a polygon takes n[k]
 * vertices from v in order, a circle one point (its centre) and radius r[k].
 * Returns 1 when (north, east) breaches them, -1 when they do not fit the store. */
int ahfence_breached(const int *kind, const int *inclusion, const int *n, const double *r, int n_zones,
                     const double *v, double north, double east);

#ifdef __cplusplus
}
#endif
