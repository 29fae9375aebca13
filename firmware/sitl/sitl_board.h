// sitl_board.h — the board the standalone SITL binary runs: the flight application
// (FlightApp, the code the Teensy flies) on the host simulation HAL of firmware/hostlib,
// with the register-level chip models on its I2C bus, the two XH430 models on its RS485
// UART and the ESC pins read back from the sim PWM. The binary's UDP / serial links and
// parameter file are the HAL's ports (capi/app_board.h).
//
// What the chips measure comes from one of two places:
//   bench  no simulator connected: a vehicle standing level and still at the origin
//          (props off): the IMUs read +g along z and no rotation (with noise), the magnetometers
//          the Earth field, the barometers standard pressure, the servos hold 0 rad,
//          and the companion camera (an in-memory link) sees the vehicle at the origin
//          at 30 Hz, so the estimator converges and the pre-arm checks can pass.
//   HIL    HIL_SENSOR frames (PX4-style lockstep: the simulator's time_usec is the
//          clock): each one sets the chips, advances the firmware to its time and is
//          answered with HIL_ACTUATOR_CONTROLS from the pins the firmware drives.
#pragma once

#include <cstdint>

#include "capi/app_board.h"
#include "hal/sim_mem_io.h"
#include "mavlink/mav.h"

namespace ah::sitl {

// The companion link of the bench camera (the firmware's side and the camera's).
using CompanionLink = hostlib::MemLink<4096, 8192>;

// Chips and servos at power-on, then the flight application with these ports (false:
// a module refused its configuration; it still runs, outputs at minimum).
bool board_boot(const hostlib::BoardPorts &ports, double battery_v);

// The bench vehicle's measurements into the chips (see above; the IMU with white noise:
// call once per step).
void bench_sensors();
// One bench camera frame on the companion link (VISION_POSITION_ESTIMATE, stamped now).
void bench_camera(CompanionLink &link);

// A HIL_SENSOR into the chips: FRD body axes (MAVLink HIL_SENSOR) turned to the FLU the
// chips are mounted in; field in gauss, pressure in hPa. False: a non-finite value
// (nothing changed).
bool hil_sensors(const mavlink_hil_sensor_t &h);

// dt_us of firmware time: the pass at the start of the period, the XH430 models answer
// what it sent with the joints at theta / theta_dot [rad, rad/s], then the rest.
void board_step(uint32_t dt_us, const double theta[2], const double theta_dot[2]);

// HIL_ACTUATOR_CONTROLS of the outputs now: controls[0..3] the ESC pins' pulses as 0..1
// of the vehicle's pulse range, controls[4..5] the servos' goal current as -1..1 of the
// XH430's current limit (the convention of aerohook hil).
void board_controls(float controls[16]);

}  // namespace ah::sitl
