// units.h — physical constants the drivers convert with.
#pragma once

namespace ah::drivers {
constexpr double kStandardGravity = 9.80665;            // m/s^2 per g
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr double kTeslaPerGauss = 1e-4;
}  // namespace ah::drivers
