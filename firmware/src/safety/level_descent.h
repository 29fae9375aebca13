// level_descent.h — the failsafe's flight without the estimator, pure: level the
// vehicle on the best attitude source left and come down at a fixed throttle ramp.
//
// Thrust: T/W = 1 - accel_frac until the sink rate reaches sink_speed (t = v / (a g)),
// then T/W = 1 (a coast at that rate, from any height). While the camera measures its
// own height, the same ramp is the target of a proportional sink-rate loop instead,
// T/W = 1 - kv (v_z + v_target) within [1 - 2 accel_frac, 1 + 2 accel_frac]: a trim
// error no longer integrates into sink speed, and on the ground the thrust stays below
// the weight (no bounce back into the air). The throttle comes from the
// hover throttle held when the failsafe began: u = u_hover sqrt(T/W), since a rotor's
// thrust is k_t (k_r u)^2 (eq 3.23, 3.24); each rotor keeps the share it had in the
// hover (the controller's integrators had trimmed out the vehicle's imbalance). After touchdown (the land detector) the
// throttle ramps to zero in idle_s.
// Attitude: a PD law on the tilt of the body z axis from the world's up (or, while the
// camera measures the horizontal velocity, from the direction that brakes it:
// a = -kh v, so a touchdown does not trip over a foot), as a torque
// tau = J (kp e + ki int e - kd omega) (eq 4.1 with the position loop removed), mixed onto the
// four rotors by their lever arms; the source is the camera's attitude, with the body
// rate from the gyro if one is trustworthy, else from successive camera attitudes.
// With no attitude source the four trimmed throttles go on alone: a balanced
// open-loop descent.
#pragma once

#include <cstdint>

namespace ah::safety {

struct DescentConfig {
    double sink_speed = 0.4;     // FS_DESC_SPEED [m/s]
    double accel_frac = 0.05;    // of g, while the sink builds up
    // no attitude source (neither camera nor gyro): the tilt the trim misses grows with
    // the square of the time and the drift it drives with the cube, so the descent hurries
    double fast_sink_speed = 0.8;  // FS_DESC_FAST [m/s]
    double fast_accel_frac = 0.15;
    double touch_speed = 0.4;    // [m/s] sink rate the height-braked profile arrives with
    double brake_frac = 0.1;     // of g: its braking
    double kv_fast = 0.5;        // [s/m] the sink-rate loop's gain on the fast profile
    double kp = 16.0;            // [1/s^2]  (4 rad/s natural frequency)
    double kd = 6.4;             // [1/s]    (damping 0.8)
    double tilt_cmd_max = 0.5;   // [rad] error clamp
    double idle_s = 0.5;         // [s] throttle ramp to zero after touchdown
    double kv = 0.25;            // [s/m] sink-rate loop gain (T/W per m/s)
    double touchdown_tw = 0.5;   // T/W once on the ground (pressed down, not bounced off)
    double kh = 2.0;             // [1/s] horizontal velocity damping (camera), as a tilt
    double ki = 4.0;             // [1/s^3] integral of the tilt error (a trim the hover missed)
    double i_max = 0.1;          // [rad s] its clamp
    double tilt_brake_max = 0.14;  // [rad] largest tilt the damping may ask for (8 deg)
    double rotor_pos[12] = {};   // {B} [m], row i = rotor i (ah_vehicle_t.rotor_pos)
    double inertia[2] = {0.016, 0.017};  // J_xx, J_yy of the base [kg m^2]
    double k_t = 1e-5, k_r = 11.8;       // eq 3.23, 3.24
};

struct DescentInputs {
    double dt = 0.001;
    double u_hover[4] = {50, 50, 50, 50};  // [%] each rotor's hover throttle held at the failsafe's
                                           // start: the trim that balanced the vehicle
    bool cam_fresh = false;      // a new camera attitude this call
    double cam_q[4] = {1, 0, 0, 0};  // body FLU -> world ENU
    double cam_age_s = 1e9;
    bool gyro_ok = false;
    double gyro[3] = {0, 0, 0};
    bool landed = false;
    bool touchdown = false;      // on the ground: thrust to touchdown_tw, no more levelling
    double press = 0.0;          // 0..1: thrust blended towards touchdown_tw (a ramp onto the
                                 // ground where it is expected, when nothing can see it)
    bool vz_ok = false;          // the camera's own vertical speed is current
    double vz = 0.0;             // [m/s] ENU (negative sinking)
    double vxy[2] = {0, 0};      // [m/s] ENU, the camera's horizontal velocity (with vz_ok)
    bool hurry = false;          // no attitude source: the fast profile (fast_sink_speed)
    double h_ground = -1.0;      // [m] height above the expected touchdown (< 0: unknown); the sink
                                 // target brakes to touch_speed there: sqrt(v_t^2 + 2 a_b h)
    // the fast profile without any sink rate (no camera, no barometer): flown open loop from
    // the fast profile's start, accelerating to ol_speed, then braking at brake_frac of g over
    // [ol_brake_at_s, + ol_brake_s) to arrive at touch_speed (the caller's timeline to the ground
    // it expects); ol_speed <= 0: the plain ramp to fast_sink_speed
    double ol_speed = 0.0;
    double ol_brake_at_s = 0.0, ol_brake_s = 0.0;
    bool last_valid = false;     // the last good estimate below (taken once, at the first step)
    double last_q[4] = {1, 0, 0, 0};
    double last_w[3] = {0, 0, 0};  // [rad/s] body
    double last_bg[3] = {0, 0, 0};  // [rad/s] the estimator's gyro bias then
};

// Model: neither camera nor gyro, but the last good estimate (attitude and body rate) when
// the sources went: the attitude is dead-reckoned from it through the rigid body's roll and
// pitch dynamics under the levelling torques themselves (J w_dot = tau, eq 3.31 without the
// disturbances the trim cancelled), so the initial rate and tilt are nulled, not kept.
// Gyro: no camera, but a trustworthy gyro: the attitude is propagated from the last good
// estimate by the measured rate less the estimator's gyro bias (eq 3.16), the covariance the
// estimator would grow meanwhile being the gyro's noise and bias walk alone.
// Ranked best first: CameraAndGyro, Camera, Gyro, Model, None.
enum class AttitudeSource : uint8_t { None = 0, CameraAndGyro = 1, Camera = 2, Model = 3, Gyro = 4 };

class LevelDescent {
public:
    void reset() { *this = LevelDescent(); }
    // throttles [%] for this control period
    void step(const DescentConfig &c, const DescentInputs &in, float u[4]);
    AttitudeSource source() const { return src_; }
    bool idle() const { return idle_done_; }
    double t() const { return t_; }
    double t_hurry() const { return t_h_; }  // [s] since the fast profile began (0 before)

private:
    double t_ = 0, idle_t_ = 0;
    double t_h_ = 0;  // time on the fast profile (its ramp and timeline count from its start)
    bool idle_done_ = false;
    bool have_q_ = false;
    double q_[4] = {1, 0, 0, 0};
    double w_cam_[3] = {0, 0, 0};  // body rate from camera attitudes, low-passed
    double e_int_[2] = {0, 0};     // integral of the tilt error [rad s]
    double cam_dt_ = 0;
    bool have_model_ = false;
    double qm_[4] = {1, 0, 0, 0};  // dead-reckoned attitude (AttitudeSource::Model)
    double wm_[3] = {0, 0, 0};
    double bg_[3] = {0, 0, 0};     // gyro bias held from the last estimate (AttitudeSource::Gyro)
    AttitudeSource src_ = AttitudeSource::None;
};

}  // namespace ah::safety
