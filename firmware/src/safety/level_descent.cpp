// level_descent.cpp — see level_descent.h.
#include "safety/level_descent.h"

#include <cmath>

namespace ah::safety {
namespace {
constexpr double kG = 9.80665;
constexpr double kRateTau = 0.05;  // [s] low-pass of the camera-derived body rate

double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

// q <- q (x) exp(w dt / 2) to first order, renormalised
void propagate(double q[4], const double w[3], double dt)
{
    const double h = 0.5 * dt;
    const double d[4] = {-h * (q[1] * w[0] + q[2] * w[1] + q[3] * w[2]), h * (q[0] * w[0] + q[2] * w[2] - q[3] * w[1]),
                         h * (q[0] * w[1] - q[1] * w[2] + q[3] * w[0]), h * (q[0] * w[2] + q[1] * w[1] - q[2] * w[0])};
    double n = 0.0;
    for (int i = 0; i < 4; ++i) {
        q[i] += d[i];
        n += q[i] * q[i];
    }
    n = std::sqrt(n);
    for (int i = 0; i < 4; ++i) q[i] /= n;
}
}  // namespace

void LevelDescent::step(const DescentConfig &c, const DescentInputs &in, float u[4])
{
    t_ += in.dt;
    cam_dt_ += in.dt;
    if (in.cam_fresh) {
        const double *p = in.cam_q;
        if (have_q_ && cam_dt_ > 0.0 && cam_dt_ < 0.2) {
            // q_prev^-1 q_now = the rotation over cam_dt_ in the body frame: omega ~ 2 vec / dt
            const double a0 = q_[0], a1 = -q_[1], a2 = -q_[2], a3 = -q_[3];
            const double d0 = a0 * p[0] - a1 * p[1] - a2 * p[2] - a3 * p[3];
            const double d[3] = {a0 * p[1] + a1 * p[0] + a2 * p[3] - a3 * p[2],
                                 a0 * p[2] - a1 * p[3] + a2 * p[0] + a3 * p[1],
                                 a0 * p[3] + a1 * p[2] - a2 * p[1] + a3 * p[0]};
            const double s = d0 < 0.0 ? -2.0 : 2.0;
            const double k = cam_dt_ / (kRateTau + cam_dt_);
            for (int i = 0; i < 3; ++i) w_cam_[i] += k * (s * d[i] / cam_dt_ - w_cam_[i]);
        }
        for (int i = 0; i < 4; ++i) q_[i] = p[i];
        have_q_ = true;
        cam_dt_ = 0.0;
    }
    const bool cam_ok = have_q_ && in.cam_age_s < 0.3;
    if (in.last_valid && !have_model_) {
        for (int i = 0; i < 4; ++i) qm_[i] = in.last_q[i];
        for (int i = 0; i < 3; ++i) {
            wm_[i] = in.last_w[i];
            bg_[i] = in.last_bg[i];
        }
        have_model_ = true;
    }
    if (cam_ok) {
        src_ = in.gyro_ok ? AttitudeSource::CameraAndGyro : AttitudeSource::Camera;
    } else if (!have_model_) {
        src_ = AttitudeSource::None;
    } else {
        src_ = in.gyro_ok ? AttitudeSource::Gyro : AttitudeSource::Model;
    }
    if (src_ == AttitudeSource::Gyro) {  // eq 3.16 on the bias-corrected rate
        for (int i = 0; i < 3; ++i) wm_[i] = in.gyro[i] - bg_[i];
        propagate(qm_, wm_, in.dt);
    } else if (src_ == AttitudeSource::CameraAndGyro && have_model_) {
        // camera and gyro keep the propagated attitude current, should the camera go
        for (int i = 0; i < 4; ++i) qm_[i] = q_[i];
        for (int i = 0; i < 3; ++i) wm_[i] = in.gyro[i] - bg_[i];
    }

    // collective: the fixed ramp, then idle after touchdown
    if (in.hurry) t_h_ += in.dt;
    // time on the profile in force: the open-loop timeline counts from the fast profile's start
    // (the caller's ground is there); a measured sink rate ramps on from the descent's start
    const double tp = in.hurry && !in.vz_ok ? t_h_ : t_;
    const double speed = in.hurry ? (in.ol_speed > 0.0 && !in.vz_ok ? in.ol_speed : c.fast_sink_speed) : c.sink_speed;
    const double af = in.hurry ? c.fast_accel_frac : c.accel_frac;
    const double t_acc = speed / (af * kG);
    double tw = tp < t_acc ? 1.0 - af : 1.0;
    if (in.hurry && in.ol_speed > 0.0 && tp >= in.ol_brake_at_s && tp < in.ol_brake_at_s + in.ol_brake_s)
        tw = 1.0 + c.brake_frac;
    if (in.vz_ok) {
        double v_target = tp < t_acc ? af * kG * tp : speed;
        if (in.h_ground >= 0.0) {
            const double v_brake = std::sqrt(c.touch_speed * c.touch_speed + 2.0 * c.brake_frac * kG * in.h_ground);
            v_target = v_target < v_brake ? v_target : v_brake;
        }
        tw = clamp(1.0 - (in.hurry ? c.kv_fast : c.kv) * (in.vz + v_target), 1.0 - 2.0 * af, 1.0 + 2.0 * af);
    }
    if (in.press > 0.0 && tw > c.touchdown_tw) tw -= clamp(in.press, 0.0, 1.0) * (tw - c.touchdown_tw);
    if (in.touchdown && tw > c.touchdown_tw) tw = c.touchdown_tw;
    if (in.landed) {
        idle_t_ += in.dt;
        tw *= clamp(1.0 - idle_t_ / c.idle_s, 0.0, 1.0);
        idle_done_ = idle_t_ >= c.idle_s;
    }
    const double scale = std::sqrt(tw);
    const double u0 = 0.25 * (in.u_hover[0] + in.u_hover[1] + in.u_hover[2] + in.u_hover[3]) * scale;
    double du[4] = {0, 0, 0, 0};
    if (src_ != AttitudeSource::None && !in.landed && !in.touchdown && u0 > 1.0) {
        // world up in the body frame: (R[2][0], R[2][1], R[2][2]); rotating the body
        // about z_B x up brings its z axis up: small-angle error (-R21, R20)
        // the wanted thrust direction in {W}: up, tilted to brake the horizontal drift
        double up[3] = {0.0, 0.0, 1.0};
        if (in.vz_ok) {
            const double amax = kG * std::tan(c.tilt_brake_max);
            up[0] = clamp(-c.kh * in.vxy[0], -amax, amax) / kG;
            up[1] = clamp(-c.kh * in.vxy[1], -amax, amax) / kG;
        }
        // ... in the body frame: R^T up (R from the camera's quaternion, eq 3.6)
        const bool reckoned = src_ == AttitudeSource::Model || src_ == AttitudeSource::Gyro;
        const double *qa = reckoned ? qm_ : q_;
        const double w = qa[0], x = qa[1], y = qa[2], z = qa[3];
        const double r00 = 1 - 2 * (y * y + z * z), r01 = 2 * (x * y - w * z);
        const double r10 = 2 * (x * y + w * z), r11 = 1 - 2 * (x * x + z * z);
        const double r20 = 2.0 * (x * z - w * y), r21 = 2.0 * (y * z + w * x);
        const double ub[2] = {r00 * up[0] + r10 * up[1] + r20 * up[2], r01 * up[0] + r11 * up[1] + r21 * up[2]};
        // rotating the body about z_B x ub brings its z axis there: small-angle error (-ub_y, ub_x)
        const double e[2] = {clamp(-ub[1], -c.tilt_cmd_max, c.tilt_cmd_max), clamp(ub[0], -c.tilt_cmd_max, c.tilt_cmd_max)};
        const double *om = src_ == AttitudeSource::CameraAndGyro ? in.gyro : reckoned ? wm_ : w_cam_;
        for (int i = 0; i < 2; ++i) e_int_[i] = clamp(e_int_[i] + e[i] * in.dt, -c.i_max, c.i_max);
        const double tau[2] = {c.inertia[0] * (c.kp * e[0] + c.ki * e_int_[0] - c.kd * om[0]),
                               c.inertia[1] * (c.kp * e[1] + c.ki * e_int_[1] - c.kd * om[1])};
        // rotor i at (x_i, y_i) with thrust T_i along z_B: tau_x = sum y_i T_i,
        // tau_y = -sum x_i T_i; least-norm split per axis
        double sx = 0.0, sy = 0.0;
        for (int i = 0; i < 4; ++i) {
            sx += c.rotor_pos[3 * i] * c.rotor_pos[3 * i];
            sy += c.rotor_pos[3 * i + 1] * c.rotor_pos[3 * i + 1];
        }
        const double dT_du = 2.0 * c.k_t * c.k_r * c.k_r * u0;  // d/du of k_t (k_r u)^2
        for (int i = 0; i < 4 && sx > 0.0 && sy > 0.0 && dT_du > 0.0; ++i) {
            const double dT = tau[0] * c.rotor_pos[3 * i + 1] / sy - tau[1] * c.rotor_pos[3 * i] / sx;
            du[i] = clamp(dT / dT_du, -0.3 * u0, 0.3 * u0);
        }
        if (src_ == AttitudeSource::Model) {
            // the torques just commanded turn the dead-reckoned body (eq 3.16 for q)
            wm_[0] += tau[0] / c.inertia[0] * in.dt;
            wm_[1] += tau[1] / c.inertia[1] * in.dt;
            propagate(qm_, wm_, in.dt);
        }
    }
    for (int i = 0; i < 4; ++i) u[i] = static_cast<float>(clamp(in.u_hover[i] * scale + du[i], 0.0, 100.0));
}

}  // namespace ah::safety
