// flight_outputs.cpp — the output phase of a FlightApp pass: the throttles to the
// ESC outputs (esc/, which refuses them unless armed and times out a stuck loop) and
// the joint currents to the servo chain (dynamixel/, written on its next bus cycle).
#include "app/flight_app.h"

namespace ah::app {

void FlightApp::write_outputs(const float u[esc::kNumMotors], const double amps[AH_NUM_JOINTS], uint32_t now_us)
{
    esc_.set_throttle(u, now_us);
    // the controller's currents: eq 4.5 inverted with friction compensated and the
    // current clamp applied (ah_arm_current); the torque alone would lose the friction
    // compensation and the joints would crawl behind their reference
    for (uint8_t j = 0; j < AH_NUM_JOINTS; ++j) chain_.set_current(j, amps[j], now_us);
}

}  // namespace ah::app
