// rate_selfcheck.cpp — the SITL binary's self-check: the vehicle parameters and the
// attitude integration from gyro rates (shared_c's ah_quat_propagate, eq 3.16).
#include "rate_selfcheck.h"

#include "aerohook/ah_rotation.h"
#include "app/vehicle_default.h"
#include "hal/hal.h"

namespace ah::sitl {
namespace {
Status g_status;            // firmware state lives in one place, set up once
ah_vehicle_t g_vehicle;
}  // namespace

void setup()
{
    ah_vehicle_default(&g_vehicle);
    g_status.loops = 0;
    g_status.q[0] = 1.0;
    g_status.q[1] = g_status.q[2] = g_status.q[3] = 0.0;
    hal::debug_write(ah_vehicle_check(&g_vehicle) == AH_OK ? "aerohook: parameters ok\n"
                                                           : "aerohook: parameters INVALID\n");
}

void step(const double omega_B[3], double dt)
{
    double next[4];
    ah_quat_propagate(g_status.q, omega_B, dt, next);
    for (int i = 0; i < 4; ++i) g_status.q[i] = next[i];
    ++g_status.loops;
}

const Status &status() { return g_status; }

}  // namespace ah::sitl
