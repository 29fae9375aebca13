// flight_safety.cpp — FlightApp's side of the failsafes: the sensor-loss monitors and
// the estimator-independent land detector feed the node's failsafe machine (one call
// before each node update), and while the machine commands the levelled descent it
// flies the vehicle instead of the controller and disarms it on touchdown. Servo loss
// parks the arm (joint targets to the hanging pose, the thesis's theta = 0) and aborts
// a running mission. Every threshold is a parameter (params.toml FS_*, LD_*).
#include <cmath>

#include "app/flight_app.h"
#include "app/flight_app_internal.h"
#include "mavlink/failsafe.h"

namespace ah::app {
namespace {
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr double kHoverTau = 1.0;   // [s] low-pass of the hover throttle the land detector compares with
constexpr double kTrimTau = 0.3;    // [s] low-pass of each rotor's trim: a level descent may need it
                                    // within a second of hover
constexpr double kHoverBand = 0.1;  // both learnt only within this fraction of hover (not while
                                    // throttling down on the ground)
constexpr double kG = 9.80665;
constexpr double kPressRampS = 0.5;       // [s] thrust ramp onto the expected ground (no source left)
constexpr double kNoSourceMarginS = 0.3;  // pressed down this long before "landed" (no source left)
constexpr double kNoSourceSlack = 1.0;   // the ramp's time to the ground, stretched by this
constexpr double kMinDescentH = 0.3;      // [m] least height a descent is assumed to start from
constexpr double kPressH = 0.05;  // [m] above the expected ground (barometer): the thrust ramps down from here

double pr_ceiling(const mav::Params &pr) { return pr.f(AH_PARAM_GF_MAX_ALT) > 0 ? pr.f(AH_PARAM_GF_MAX_ALT) : 100.0; }
}  // namespace

// The open-loop timeline of the fast profile (no source left, no sink rate either) down the
// last estimated height above the arming point: accelerate at fast_accel_frac of g to the
// peak speed, coast, brake at brake_frac of g to touch_speed; a short drop lowers the peak
// (v^2 (1/2a + 1/2b) = h + v_t^2 / 2b). Returns the time to the ground.
double FlightApp::no_source_profile(double &peak, double &brake_at, double &brake_s) const
{
    const safety::DescentConfig dc{};
    const double v_max = node_.params().f(AH_PARAM_FS_DESC_FAST), a = dc.fast_accel_frac * kG;
    const double b = dc.brake_frac * kG, vt = dc.touch_speed, h = descent_h_;
    peak = brake_at = brake_s = 0.0;
    if (!(v_max > 0.0)) return 30.0;
    double v = std::sqrt((h + vt * vt / (2.0 * b)) / (0.5 / a + 0.5 / b));
    v = v > v_max ? v_max : (v < vt ? vt : v);
    const double d_a = v * v / (2.0 * a), d_b = (v * v - vt * vt) / (2.0 * b);
    const double t_c = h > d_a + d_b ? (h - d_a - d_b) / v : 0.0;
    peak = v;
    brake_at = v / a + t_c;
    brake_s = (v - vt) / b;
    // x kNoSourceSlack: the trim held from the hover is not exact, the coast can be slower
    return kNoSourceSlack * (brake_at + brake_s);
}

double FlightApp::no_source_touchdown_s() const
{
    double peak, at, len;
    return no_source_profile(peak, at, len);
}

void FlightApp::safety_reset(uint32_t now_us)
{
    monitor_.reset(now_us);
    land_det_.reset();
    descent_.reset();
    // hover throttle of the nominal vehicle until the controller has flown: eq 3.23, 3.24
    double m = 0.0;
    for (const ah_body_t &b : vehicle_.bodies) m += b.mass;
    hover_u_ = std::sqrt(m * kG / (4.0 * vehicle_.k_t)) / vehicle_.k_r;
    for (int k = 0; k < 4; ++k) hover_rotor_[k] = hover_held_[k] = hover_u_;
    descent_on_ = arm_safe_done_ = false;
    descent_h_ = pr_ceiling(node_.params());
    cam_seen_time_ = descent_cam_time_ = 0;
    cam_rx_us_ = safety_us_ = baro_rx_us_ = now_us;
    baro_seen_t_ = 0;
    dxl_cycles_seen_ = 0;
}

void FlightApp::safety_inputs(uint32_t now_us, mav::VehicleInputs &in)
{
    const mav::Params &pr = node_.params();
    safety::MonitorConfig mc;
    mc.imu_timeout_us = static_cast<uint32_t>(pr.f(AH_PARAM_FS_IMU_TIMEOUT) * 1e6f);
    mc.stuck_us = static_cast<uint32_t>(pr.f(AH_PARAM_FS_STUCK_S) * 1e6f);
    mc.rate_max = pr.f(AH_PARAM_FS_RATE_MAX) * kDegToRad;
    mc.tilt_max = pr.f(AH_PARAM_FS_TILT_MAX) * kDegToRad;
    mc.servo_timeout_us = static_cast<uint32_t>(pr.f(AH_PARAM_FS_SERVO_S) * 1e6f);
    const sensors::HubOutput &o = hub_.output();
    const bool armed = node_.outputs().armed && esc_.armed();
    monitor_.imu(mc, now_us, o.imu_fresh, o.imu.gyro, o.imu.accel);
    monitor_.attitude(mc, est_.q, armed && !land_det_.landed() && source_ == StateSource::Estimator);
    const bool new_cycle = chain_.cycles() != dxl_cycles_seen_;
    dxl_cycles_seen_ = chain_.cycles();
    const bool answered = new_cycle && chain_.joint(0).healthy && chain_.joint(1).healthy;
    monitor_.servos(mc, now_us, chain_.phase() == dxl::ChainPhase::Running, answered);
    const safety::MonitorState &ms = monitor_.state();

    // the camera's own pose, as it arrived (the estimator is not asked)
    const mav::CameraPose &cam = node_.outputs().camera;
    const bool cam_new = cam.time_us != cam_seen_time_ && cam.time_us != 0;
    if (cam_new) {
        cam_seen_time_ = cam.time_us;
        cam_rx_us_ = now_us;
    }
    safety::LandConfig lc;
    lc.still_s = pr.f(AH_PARAM_LD_STILL_S);
    // no source left: landed once a descent from the height it began at (the last
    // estimate above the arming point, at least 1 m, at most the fence ceiling) is over
    // (+ the camera's 0.3 s timeout: the fast profile starts when the camera has gone too)
    lc.max_descent_s = no_source_touchdown_s() + kPressRampS + kNoSourceMarginS + 0.3;
    safety::LandInputs li;
    li.dt = static_cast<uint32_t>(now_us - safety_us_) * 1e-6;
    safety_us_ = now_us;
    li.armed = armed;
    li.level_descent = descent_on_;
    double u_mean = 0.0;
    for (float v : diag_.throttle_cmd) u_mean += v * 0.25;
    li.thrust_frac = hover_u_ > 0.0 ? (u_mean / hover_u_) * (u_mean / hover_u_) : 0.0;  // T ~ u^2 (eq 3.24)
    li.cam_fresh = cam_new;
    li.cam_z = cam.pos[2];
    li.cam_xy[0] = cam.pos[0];
    li.cam_xy[1] = cam.pos[1];
    li.cam_age_s = static_cast<uint32_t>(now_us - cam_rx_us_) * 1e-6;
    // the barometer in use, as it arrived (its own bus and chip: it outlives IMUs and camera)
    li.baro_fresh = o.baro_sel.active != sensors::Source::none && o.baro.t_us != baro_seen_t_ &&
                    o.baro.pressure_pa > 0.0;
    if (li.baro_fresh) {
        baro_seen_t_ = o.baro.t_us;
        baro_rx_us_ = now_us;
        li.baro_z = pressure_altitude(o.baro.pressure_pa, cfg_.sea_level_pa);
    }
    li.baro_age_s = static_cast<uint32_t>(now_us - baro_rx_us_) * 1e-6;
    li.imu_ok = o.imu_fresh && !ms.imu_lost && !ms.imu_stuck && !(node_.failsafe_active() & mav::kFsStuck);
    for (int k = 0; k < 3; ++k) {
        li.accel[k] = o.imu.accel[k];
        li.gyro[k] = o.imu.gyro[k];
    }
    land_det_.update(lc, li);

    in.safety.landed = land_det_.landed();
    in.safety.imu_lost = ms.imu_lost;
    in.safety.imu_stuck = ms.imu_stuck;
    in.safety.attitude_limit = ms.attitude_limit;
    in.safety.servo_lost = ms.servo_lost;
    in.safety.cam_usable_valid = cam_usable_;
    in.safety.cam_usable_us = cam_usable_us_;
    diag_.ld_landed = land_det_.landed();
}

// The arm during the levelled descent: held still where it was when the descent began,
// by the arm loop alone (PD + I around a reference at rest, eq 4.5 currents). A moving
// arm's reaction torque and a changed centre of mass would unbalance the hover trim the
// descent flies on (parking it in the hanging pose moves the centre of mass too).
void FlightApp::descent_arm_hold(double amps[AH_NUM_JOINTS])
{
    const dxl::JointState &a = chain_.joint(0), &b = chain_.joint(1);
    for (int j = 0; j < AH_NUM_JOINTS; ++j) amps[j] = 0.0;
    if (!(a.healthy && b.healthy)) return;  // no reading: the servos are lost, nothing to hold with
    const double th[2] = {a.position_rad, b.position_rad}, thd[2] = {a.velocity_rad_s, b.velocity_rad_s};
    const double dt = cfg_.rates.control_us * 1e-6;
    double acc[2], tau[2];
    if (ah_arm_traj_step(&ctrl_.arm, &arm_hold_.traj, joint_hold_, th, dt, nullptr) != AH_OK ||
        ah_arm_accel_cmd(&ctrl_.arm, &arm_hold_, th, thd, dt, 0, acc) != AH_OK)
        return;
    for (int j = 0; j < AH_NUM_JOINTS; ++j) tau[j] = ctrl_.arm.inertia_nom[j] * acc[j];
    if (ah_arm_current(&vehicle_, &ctrl_.arm, tau, arm_hold_.traj.vel, amps, nullptr) != AH_OK)
        for (int j = 0; j < AH_NUM_JOINTS; ++j) amps[j] = 0.0;
}

bool FlightApp::safety_control(uint32_t now_us, float u[esc::kNumMotors], double amps[AH_NUM_JOINTS])
{
    mav::CommandOutputs &cmd = node_.outputs_mut();
    diag_.fs_action = cmd.fs_action;
    if (cmd.arm_safe) {  // servos lost: the arm parked (whatever else asks), a mission aborted once
        for (double &t : sp_.joint_target) t = 0.0;
        const mission::Phase ph = mission_.phase();
        if (!arm_safe_done_ && ph != mission::Phase::Idle && ph != mission::Phase::Done) mission_.abort_command();
        arm_safe_done_ = true;
    }
    if (!cmd.arm_safe) arm_safe_done_ = false;
    if (!cmd.level_descent) {
        if (descent_on_) descent_.reset();
        descent_on_ = false;
        if (have_control_ && !land_det_.landed()) {  // the hover throttle while the controller flies
            double m = 0.0;
            for (double v : diag_.ctrl.throttle) m += v * 0.25;
            const double a = (cfg_.rates.control_us * 1e-6) / kHoverTau;
            const double at = (cfg_.rates.control_us * 1e-6) / kTrimTau;
            // only near hover: pressed into the ground after touchdown the controller
            // throttles down, and learning that as "hover" would hide the contact from the
            // land detector (the ratio back at 1 within a second)
            if (std::isfinite(m) && m > 0.0 && std::fabs(m - hover_u_) < kHoverBand * hover_u_) {
                hover_u_ += a * (m - hover_u_);
                for (int k = 0; k < 4; ++k) hover_rotor_[k] += at * (diag_.ctrl.throttle[k] - hover_rotor_[k]);
            }
        }
        return false;
    }
    if (!descent_on_) {
        descent_on_ = true;
        const double ceiling = pr_ceiling(node_.params());
        const double h = est_.x[AH_EST_POS + 2] - arm_z_;
        descent_h_ = std::isfinite(h) ? (h < kMinDescentH ? kMinDescentH : (h > ceiling ? ceiling : h)) : ceiling;
        // the height above the arming point from here on: the barometer's change added to it
        descent_h0_ = std::isfinite(h) ? h : ceiling;
        have_baro0_ = land_det_.baro_ok();
        baro_z0_ = land_det_.baro_z();
        for (int k = 0; k < 4; ++k) hover_held_[k] = hover_rotor_[k];
        descent_.reset();
        for (int j = 0; j < AH_NUM_JOINTS; ++j) joint_hold_[j] = chain_.joint(j).position_rad;
        ah_arm_reset(&arm_hold_);
    }
    descent_arm_hold(amps);
    const mav::Params &pr = node_.params();
    safety::DescentConfig dc;
    dc.sink_speed = pr.f(AH_PARAM_FS_DESC_SPEED);
    dc.fast_sink_speed = pr.f(AH_PARAM_FS_DESC_FAST);
    for (int k = 0; k < 12; ++k) dc.rotor_pos[k] = vehicle_.rotor_pos[k];
    dc.inertia[0] = vehicle_.bodies[0].inertia[0];
    dc.inertia[1] = vehicle_.bodies[0].inertia[4];
    dc.k_t = vehicle_.k_t;
    dc.k_r = vehicle_.k_r;
    const sensors::HubOutput &o = hub_.output();
    const safety::MonitorState &ms = monitor_.state();
    safety::DescentInputs di;
    di.dt = cfg_.rates.control_us * 1e-6;
    for (int k = 0; k < 4; ++k) di.u_hover[k] = hover_held_[k];
    const mav::CameraPose &cam = cmd.camera;
    static_assert(sizeof di.cam_q == sizeof cam.q, "quaternions");
    for (int k = 0; k < 4; ++k) di.cam_q[k] = cam.q[k];
    di.cam_fresh = cam.time_us != descent_cam_time_ && cam.time_us != 0;
    descent_cam_time_ = cam.time_us;
    di.cam_age_s = static_cast<uint32_t>(now_us - cam_rx_us_) * 1e-6;
    di.gyro_ok = o.imu_fresh && !ms.imu_lost && !ms.imu_stuck && !(node_.failsafe_active() & mav::kFsStuck);
    for (int k = 0; k < 3; ++k) di.gyro[k] = o.imu.gyro[k];
    di.landed = land_det_.landed();
    // with neither gyro nor camera the touchdown is where the fixed ramp puts the ground:
    // the thrust ramps down from then on (the trimmed hover thrust would bounce it over its
    // feet; a ramp, not a step, in case the ground is a little further)
    di.touchdown = land_det_.touchdown();
    // the estimate the sources left behind: where the dead-reckoned attitude starts
    di.last_valid = std::isfinite(est_.q[0]) && std::isfinite(est_.omega_hat[0]);
    for (int k = 0; k < 4; ++k) di.last_q[k] = est_.q[k];
    for (int k = 0; k < 3; ++k) {
        di.last_w[k] = est_.omega_hat[k];
        di.last_bg[k] = est_.x[AH_EST_BG + k];
    }
    // the sink rate: the camera's, else the barometer's (no horizontal velocity then)
    di.vz_ok = di.cam_age_s < 0.3;
    di.vz = land_det_.cam_vz();
    di.vxy[0] = land_det_.cam_vx();
    di.vxy[1] = land_det_.cam_vy();
    if (!di.vz_ok && land_det_.baro_ok()) {
        di.vz_ok = true;
        di.vz = land_det_.baro_vz();
        di.vxy[0] = di.vxy[1] = 0.0;
    }
    if (!di.gyro_ok && di.cam_age_s >= 0.3) {
        di.hurry = true;
        if (have_baro0_ && land_det_.baro_ok()) {  // the ground where the barometer puts it
            const double hb = descent_h0_ + land_det_.baro_z() - baro_z0_;
            di.h_ground = hb > 0.0 ? hb : 0.0;
            di.press = hb >= kPressH ? 0.0 : (hb <= 0.0 ? 1.0 : 1.0 - hb / kPressH);
        } else {  // where the open-loop timeline puts it
            const double t = descent_.t_hurry() - no_source_profile(di.ol_speed, di.ol_brake_at_s, di.ol_brake_s);
            di.press = t <= 0.0 ? 0.0 : (t >= kPressRampS ? 1.0 : t / kPressRampS);
        }
    }
    descent_.step(dc, di, u);
    diag_.descent_source = static_cast<uint8_t>(descent_.source());
    if (descent_.idle()) node_.disarm("landed (impact / stillness detector)");
    return true;
}

}  // namespace ah::app
