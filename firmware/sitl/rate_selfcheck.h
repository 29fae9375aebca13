// rate_selfcheck.h — the attitude-integration self-check the standalone SITL binary
// (sitl_main.cpp) runs: set-up once, then one call per loop pass. Host-only: the
// one flight application (drivers, estimator, control, actuators, MAVLink in one
// scheduler) is FlightApp, firmware/src/app/flight_app.h.
#pragma once

#include <cstdint>

namespace ah::sitl {

struct Status {
    uint32_t loops;      // main-loop passes so far
    double q[4];         // attitude propagated from the rate input [w, x, y, z]
};

void setup();
// One pass of the 1 kHz loop: omega_B is the body rate [rad/s], dt the period [s].
void step(const double omega_B[3], double dt);
const Status &status();

}  // namespace ah::sitl
