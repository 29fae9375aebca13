// flight_app_internal.h — what the files of FlightApp (flight_*.cpp) share and
// nothing else includes.
#pragma once

#include <cmath>
#include <cstdint>

#include "mavlink/mav.h"

namespace ah::app {

// a deadline on the wrapping microsecond clock has passed
inline bool due(uint32_t now, uint32_t at) { return static_cast<int32_t>(now - at) >= 0; }

// Barometric altitude of the ICAO standard atmosphere (troposphere); its users only take
// differences (the estimator sets its datum from the first samples, the land detector a rate).
inline double pressure_altitude(double p_pa, double p0_pa) { return 44330.0 * (1.0 - std::pow(p_pa / p0_pa, 0.190295)); }

inline constexpr double kPi = 3.14159265358979323846;

inline constexpr uint32_t kSensorBits = MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_3D_ACCEL |
                                        MAV_SYS_STATUS_SENSOR_3D_MAG | MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE |
                                        MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS;
// the redundant IMU (the chip not in use)
inline constexpr uint32_t kSensorBits2 = MAV_SYS_STATUS_SENSOR_3D_GYRO2 | MAV_SYS_STATUS_SENSOR_3D_ACCEL2;

}  // namespace ah::app
