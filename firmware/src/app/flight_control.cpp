// flight_control.cpp — the control phase of a FlightApp pass: the setpoint (host,
// ground station, mission or LAND descent), the UAM controller step and the choice
// between controller, failsafe descent, ground idle and motor test; the result goes
// out through write_outputs (flight_outputs.cpp).
#include "app/flight_app.h"

#include <cmath>

namespace ah::app {

bool FlightApp::set_setpoint(const double p_W[3], double yaw, uint32_t now_us)
{
    if (!(std::isfinite(p_W[0]) && std::isfinite(p_W[1]) && std::isfinite(p_W[2]) && std::isfinite(yaw))) return false;
    for (int i = 0; i < 3; ++i) {
        sp_.p[i] = p_W[i];
        sp_.v[i] = sp_.a[i] = 0.0;
    }
    sp_.yaw = yaw;
    sp_host_us_ = now_us;
    sp_host_seen_ = true;
    return true;
}

bool FlightApp::set_joint_target(const double theta[AH_NUM_JOINTS], uint32_t now_us)
{
    (void)now_us;
    for (int j = 0; j < AH_NUM_JOINTS; ++j) {
        if (!std::isfinite(theta[j])) return false;
    }
    for (int j = 0; j < AH_NUM_JOINTS; ++j) sp_.joint_target[j] = theta[j];  // clamped by the controller
    return true;
}

void FlightApp::set_feedforward(int ff_bits)
{
    // through the parameter: a ground station reading UAM_FF sees what flies
    (void)node_.set_param_int(AH_PARAM_UAM_FF, ff_bits & (AH_UAM_FF_BASE | AH_UAM_FF_JOINT));
    apply_params();
}

void FlightApp::control_task(uint32_t now_us)
{
    double xi[AH_NQ], nu[AH_NV];
    current_state(xi, nu);
    const mav::CommandOutputs &cmd = node_.outputs();
    const bool armed = cmd.armed && esc_.armed();

    // a position target from the ground station newer than the host's setpoint wins
    const mav::PositionSetpoint &ns = cmd.setpoint;
    if (ns.valid && ns.time_us != node_sp_used_us_ &&
        (!sp_host_seen_ || static_cast<int32_t>(ns.time_us - sp_host_us_) > 0)) {
        node_sp_used_us_ = ns.time_us;
        for (int i = 0; i < 3; ++i) {
            sp_.p[i] = ns.pos[i];
            sp_.v[i] = sp_.a[i] = 0.0;
        }
        sp_.yaw = ns.yaw;
    }
    if (armed && !was_armed_) {
        arm_z_ = xi[2];
        if (!sp_host_seen_ && !ns.valid) {  // nothing commanded: hold where we are
            for (int i = 0; i < 3; ++i) sp_.p[i] = xi[i];
        }
    }
    was_armed_ = armed;

    // an active mission owns the setpoint (its aborts land it: a failsafe LAND aborts it)
    const bool mission_flying = mission_step(xi, nu, armed, now_us);

    // LAND (failsafe or pilot): descend from wherever the vehicle is
    if (armed && cmd.mode == AH_MODE_LAND && !mission_flying) {
        if (!land_active_) {
            for (int i = 0; i < 3; ++i) sp_.p[i] = xi[i];
            land_active_ = true;
            land_v_ = 0.0;
            land_still_s_ = 0.0;
            land_idle_ = false;
        }
        // touchdown: near the arming height and still for kLandIdleS -> rotors to idle
        // and the integrators cleared (they wind up against the ground: the allocation
        // then raised the collective to make their torques and lifted the vehicle off)
        // Once the estimator has failed, ground contact comes from the estimator-independent
        // land detector as well (low thrust, no vertical acceleration, still): a failed
        // estimate that reads "down" in the air cuts nothing. With a healthy estimate the
        // detector cannot gate the idle: it needs the low thrust that only the idle brings.
        const bool est_failed = (node_.failsafe_active() & mav::kFsEstimator) != 0;
        const bool still = (!est_failed || land_det_.landed()) && !diag_.airborne && std::fabs(nu[2]) < kLandStillVz;
        land_still_s_ = still ? land_still_s_ + cfg_.rates.control_us * 1e-6 : 0.0;
        if (land_still_s_ >= kLandIdleS) land_idle_ = true;
        // the descent rate ramps up at kLandAccel (position, velocity and acceleration
        // setpoints consistent): a step to -land_speed overshot it by 25 % in the first second
        const double dt = cfg_.rates.control_us * 1e-6;
        const double v_prev = land_v_;
        land_v_ = land_v_ + kLandAccel * dt < land_speed_ ? land_v_ + kLandAccel * dt : land_speed_;
        sp_.p[2] -= 0.5 * (v_prev + land_v_) * dt;
        sp_.v[0] = sp_.v[1] = 0.0;
        sp_.v[2] = -land_v_;
        sp_.a[0] = sp_.a[1] = 0.0;
        sp_.a[2] = -(land_v_ - v_prev) / dt;
    } else if (land_active_) {
        land_active_ = false;
        land_idle_ = false;
        sp_.v[2] = sp_.a[2] = 0.0;
    }

    float u[esc::kNumMotors] = {0.0f, 0.0f, 0.0f, 0.0f};
    double tau[AH_NUM_JOINTS] = {0.0, 0.0};
    double amps[AH_NUM_JOINTS] = {0.0, 0.0};
    if (armed && safety_control(now_us, u, amps)) {  // failsafe: the levelled open-loop descent flies
        ah_uam_reset(&ctrl_s_);
        have_control_ = false;
    } else if (armed && land_idle_) {  // on the ground in LAND: idle until the node disarms
        for (float &v : u) v = static_cast<float>(ctrl_.alloc.u_min);
        ah_uam_reset(&ctrl_s_);
        have_control_ = false;
    } else if (armed) {
        double dt = cfg_.rates.control_us * 1e-6;
        if (have_control_) {
            const double gap = static_cast<uint32_t>(now_us - last_control_us_) * 1e-6;
            if (gap > 0.0 && gap < 0.05) dt = gap;
        }
        ah_uam_output_t out;
        const int rc = ah_uam_step(&ctrl_, &ctrl_s_, &sp_, xi, nu, dt, battery_v_, &out);
        if (rc == AH_OK) {
            ++cnt_.control_steps;
            diag_.ctrl = out;
            have_control_ = true;
            last_control_us_ = now_us;
        } else {
            ++cnt_.control_errors;  // keep the last good output; the ESC timeout guards a stuck loop
        }
        for (int k = 0; k < esc::kNumMotors; ++k) u[k] = static_cast<float>(diag_.ctrl.throttle[k]);
        for (int j = 0; j < AH_NUM_JOINTS; ++j) {
            tau[j] = diag_.ctrl.joint_torque[j];
            amps[j] = diag_.ctrl.joint_current[j];
        }
    } else {
        ah_uam_reset(&ctrl_s_);  // no integrator winds up on the ground
        have_control_ = false;
        if (motor_test_ != 0) u[motor_test_ - 1] = motor_test_u_;  // the thrust stand's one motor
    }
    write_outputs(u, amps, now_us);  // flight_outputs.cpp

    for (int i = 0; i < AH_NQ; ++i) diag_.xi[i] = xi[i];
    for (int i = 0; i < AH_NV; ++i) diag_.nu[i] = nu[i];
    for (int k = 0; k < esc::kNumMotors; ++k) diag_.throttle_cmd[k] = u[k];
    for (int j = 0; j < AH_NUM_JOINTS; ++j) diag_.joint_torque_cmd[j] = tau[j];
    diag_.airborne = armed && xi[2] - arm_z_ > cfg_.airborne_height;
}

}  // namespace ah::app
