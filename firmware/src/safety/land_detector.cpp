// land_detector.cpp — see land_detector.h.
#include "safety/land_detector.h"

#include <cmath>

namespace ah::safety {
namespace {
constexpr double kG = 9.80665;
constexpr double kTakeoffS = 0.2;
constexpr double kVzTau = 0.15;  // [s] low-pass of the camera sink rate (30 Hz frames)
constexpr double kBaroVzTau = 0.1;  // [s] ... of the barometric one (up to 200 Hz)
constexpr double kBaroAgeS = 0.2;   // [s] a barometer silent this long is no height source
}  // namespace

void LandDetector::update(const LandConfig &c, const LandInputs &in)
{
    // the camera's vertical speed: differences of its heights, low-passed
    cam_t_ += in.dt;
    if (in.cam_fresh && std::isfinite(in.cam_z)) {
        if (have_cam_ && cam_t_ > 0.0 && cam_t_ < 0.5) {
            const double raw = (in.cam_z - cam_z_) / cam_t_;
            const double a = cam_t_ / (kVzTau + cam_t_);
            vz_ += a * (raw - vz_);
            for (int i = 0; i < 2; ++i) vxy_[i] += a * ((in.cam_xy[i] - cam_xy_[i]) / cam_t_ - vxy_[i]);
        } else {
            vz_ = vxy_[0] = vxy_[1] = 0.0;
        }
        have_cam_ = true;
        cam_z_ = in.cam_z;
        cam_xy_[0] = in.cam_xy[0];
        cam_xy_[1] = in.cam_xy[1];
        cam_t_ = 0.0;
    }
    const bool cam_ok = have_cam_ && in.cam_age_s < 0.3;
    // the barometer's vertical speed likewise, always kept warm (it takes over from the
    // camera mid-descent)
    baro_t_ += in.dt;
    if (in.baro_fresh && std::isfinite(in.baro_z)) {
        if (have_baro_ && baro_t_ > 0.0 && baro_t_ < 0.5) {
            const double a = baro_t_ / (kBaroVzTau + baro_t_);
            vzb_ += a * ((in.baro_z - baro_z_) / baro_t_ - vzb_);
        } else {
            vzb_ = 0.0;
        }
        have_baro_ = true;
        baro_z_ = in.baro_z;
        baro_t_ = 0.0;
    }
    baro_ok_ = have_baro_ && in.baro_age_s < kBaroAgeS;
    // the height source: the camera, else the barometer
    const bool h_ok = cam_ok || baro_ok_;
    const double vz_h = cam_ok ? vz_ : vzb_;
    const double vz_still = cam_ok ? c.vz_still : c.baro_vz_still;
    double f2 = 0.0, w2 = 0.0;
    for (int k = 0; k < 3; ++k) {
        f2 += in.accel[k] * in.accel[k];
        w2 += in.gyro[k] * in.gyro[k];
    }
    const double f_dev = std::sqrt(f2) - kG;

    if (!in.armed) {  // disarmed is on the ground, by definition
        *this = LandDetector();
        return;
    }
    if (landed_) {
        takeoff_s_ = in.thrust_frac >= c.takeoff_frac ? takeoff_s_ + in.dt : 0.0;
        if (takeoff_s_ >= kTakeoffS) {
            landed_ = false;
            still_s_ = descent_s_ = 0.0;
            descent_seen_ = impact_seen_ = touchdown_ = false;
        }
        return;
    }
    // flying
    if (in.level_descent) {
        descent_s_ += in.dt;
        if (h_ok && vz_h < -c.vz_moving) descent_seen_ = true;
        if (in.imu_ok && f_dev > c.impact) impact_seen_ = true;
    }
    bool still;
    if (h_ok) {
        still = std::fabs(vz_h) < vz_still;
    } else if (in.imu_ok) {
        still = std::fabs(f_dev) < 1.0 && std::sqrt(w2) < c.rate_still;
    } else {
        still = false;
    }
    // with a height rate as the motion source the IMU still vetoes: a body
    // rate, or a specific force away from g (a vehicle sinking on a low collective feels
    // f < g; one pressed onto the ground feels f = g) is no stillness
    if (in.imu_ok && h_ok) still = still && std::sqrt(w2) < c.rate_still && std::fabs(f_dev) < 1.0;
    if (in.level_descent && ((descent_seen_ && h_ok && std::fabs(vz_h) < vz_still) || impact_seen_)) touchdown_ = true;
    const bool contact = in.level_descent ? touchdown_ : in.thrust_frac < c.low_frac;
    still_s_ = still && contact ? still_s_ + in.dt : 0.0;
    if (still_s_ >= c.still_s) landed_ = true;
    if (in.level_descent && !h_ok && !in.imu_ok && descent_s_ >= c.max_descent_s) landed_ = true;
}

}  // namespace ah::safety
