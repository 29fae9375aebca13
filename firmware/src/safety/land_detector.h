// land_detector.h — landed / flying without the estimator, pure (time injected).
// After PX4's multicopter land detector (LandDetector / MulticopterLandDetector):
// ground contact needs low thrust and no vertical motion, landed needs that to hold
// for a while. Here vertical motion comes from sources the estimator does not own:
// the camera's own height (finite differences, low-passed), else the barometer's
// pressure altitude (the same, on its own bus and chip: it outlives the IMUs and the
// camera), and, while an IMU still delivers trustworthy samples, its specific force
// (an impact spike, then |f| ~ g and small body rates). With no source left, a descent
// that has lasted long enough to come down from the geofence ceiling counts as landed.
//
//   landed -> flying: armed and the collective above takeoff_frac of hover for 0.2 s
//   flying -> landed: still for still_s, where still needs either low thrust
//                     (below low_frac of hover, the controller pressing into the
//                     ground) or, in the levelled descent, a sink that was seen and
//                     then stopped (camera or barometer) or an impact (IMU); or the
//                     timeout above
#pragma once

#include <cstdint>

namespace ah::safety {

struct LandConfig {
    double still_s = 0.5;          // LD_STILL_S
    double takeoff_frac = 0.8;     // collective / hover to count as flying
    double low_frac = 0.6;         // collective / hover counted as "low thrust"
    double vz_still = 0.12;        // [m/s] camera sink rate counted as still
    double vz_moving = 0.2;        // [m/s] camera sink rate counted as a descent seen
    double baro_vz_still = 0.15;   // [m/s] barometric sink rate counted as still (noisier)
    double rate_still = 0.5;       // [rad/s] IMU body rate counted as still
    double impact = 3.0;           // [m/s^2] |f| - g above this: an impact
    double max_descent_s = 30.0;   // no source left: landed after this long descending
};

struct LandInputs {
    double dt = 0.001;             // [s] since the last call
    bool armed = false;
    bool level_descent = false;    // the failsafe's open-loop descent is flying
    double thrust_frac = 0.0;      // collective / hover collective
    bool cam_fresh = false;        // a new camera height this call
    double cam_z = 0.0;            // [m] ENU, camera's own measurement
    double cam_xy[2] = {0, 0};     // [m] ENU, likewise
    double cam_age_s = 1e9;        // since the last camera height
    bool baro_fresh = false;       // a new barometer sample this call
    double baro_z = 0.0;           // [m] its pressure altitude (any datum: differences only)
    double baro_age_s = 1e9;       // since the last barometer sample
    bool imu_ok = false;           // an IMU delivers trustworthy samples
    double accel[3] = {0, 0, 0};   // specific force FLU [m/s^2]
    double gyro[3] = {0, 0, 0};    // [rad/s]
};

class LandDetector {
public:
    void reset() { *this = LandDetector(); }
    void update(const LandConfig &c, const LandInputs &in);
    bool landed() const { return landed_; }
    double cam_vz() const { return vz_; }
    double cam_vx() const { return vxy_[0]; }  // the camera's horizontal velocity, low-passed
    double cam_vy() const { return vxy_[1]; }
    // the barometer's vertical speed, low-passed, and whether it is current
    double baro_vz() const { return vzb_; }
    double baro_z() const { return baro_z_; }  // [m] the latest pressure altitude
    bool baro_ok() const { return baro_ok_; }
    bool descent_seen() const { return descent_seen_; }
    bool impact_seen() const { return impact_seen_; }
    // levelled descent: the sink that was seen has stopped (camera) or an impact was
    // felt (IMU): the vehicle is on the ground, still or not
    bool touchdown() const { return touchdown_; }

private:
    bool landed_ = true;
    double takeoff_s_ = 0, still_s_ = 0, descent_s_ = 0;
    bool have_cam_ = false;
    double cam_z_ = 0, cam_t_ = 0, vz_ = 0;
    double cam_xy_[2] = {0, 0}, vxy_[2] = {0, 0};
    bool have_baro_ = false, baro_ok_ = false;
    double baro_z_ = 0, baro_t_ = 0, vzb_ = 0;
    bool descent_seen_ = false, impact_seen_ = false, touchdown_ = false;
};

}  // namespace ah::safety
