// flight_app.cpp — the scheduler and the glue between sensors, estimator,
// controller, actuators and the MAVLink node (see flight_app.h for the task list).
#include "app/flight_app.h"

#include <cmath>

#include "aerohook/ah_kinematics.h"
#include "app/vehicle_default.h"
#include "hal/hal.h"
#include "mavlink/text.h"

namespace ah::app {
namespace {

bool due(uint32_t now, uint32_t at) { return static_cast<int32_t>(now - at) >= 0; }

// Barometric altitude of the ICAO standard atmosphere (troposphere); the estimator
// only uses differences (its datum is set from the first samples).
double pressure_altitude(double p_pa, double p0_pa) { return 44330.0 * (1.0 - std::pow(p_pa / p0_pa, 0.190295)); }

// Hook below the base CoM with the arm hanging (theta = 0): where the mission puts the
// base over the loop. Falls back to the mission's default when the model refuses.
double hanging_hook_drop(const ah_vehicle_t &v, double fallback)
{
    const double xi[AH_NQ] = {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    ah_kin_t k;
    if (ah_kinematics(&v, xi, &k) != AH_OK || !(k.hook_W[2] < 0.0)) return fallback;
    return -k.hook_W[2];
}

constexpr double kPi = 3.14159265358979323846;

constexpr uint32_t kSensorBits = MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_3D_ACCEL |
                                 MAV_SYS_STATUS_SENSOR_3D_MAG | MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE |
                                 MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS;

}  // namespace

bool FlightApp::setup(const AppIo &io, const AppConfig &cfg, uint32_t now_us)
{
    cfg_ = cfg;
    cnt_ = AppCounters{};
    diag_ = AppDiag{};
    bool ok = true;
    ah_vehicle_default(&vehicle_);
    ok &= ah_vehicle_check(&vehicle_) == AH_OK;

    sensors::HubConfig hc = cfg.hub;
    hc.lsm_bus = io.lsm_bus;
    hc.gy87_bus = io.gy87_bus;
    hc.lis_bus = io.lis_bus;
    hc.bmp388_bus = io.bmp388_bus;
    // each distinct sensor bus once, for the error counts in SYS_STATUS
    n_buses_ = 0;
    hal::I2cBus *const all[4] = {io.lsm_bus, io.gy87_bus, io.lis_bus, io.bmp388_bus};
    for (hal::I2cBus *b : all) {
        bool seen = b == nullptr;
        for (int k = 0; k < n_buses_; ++k) seen = seen || buses_[k] == b;
        if (!seen) buses_[n_buses_++] = b;
    }
    ok &= hub_.setup(hc);

    ah_est_default_params(&vehicle_, &est_p_);
    const double q0[4] = {1.0, 0.0, 0.0, 0.0};  // level; the magnetometer settles the heading
    ok &= ah_est_init(&est_, &est_p_, q0, nullptr, nullptr) == AH_OK;
    have_predict_ = false;
    safety_reset(now_us);

    ok &= ah_uam_init(&ctrl_, &vehicle_) == AH_OK;
    ah_uam_reset(&ctrl_s_);
    sp_ = ah_uam_setpoint_t{};
    sp_host_seen_ = false;
    node_sp_used_us_ = 0;
    have_control_ = false;
    land_active_ = false;
    was_armed_ = false;
    mission_ = mission::Mission(cfg.mission);
    mission_desc_ = mission::Description{};
    mission_desc_.hook_drop = hanging_hook_drop(vehicle_, mission_desc_.hook_drop);
    mission_loaded_ = false;
    mission_seen_ = mission::Phase::Idle;
    mission_clock_init_ = false;

    dxl::ChainConfig chc = cfg.chain;
    dxl::apply_vehicle(chc, vehicle_);
    ok &= servo_bus_.begin(chc, cfg.dxl_baud, cfg.dxl_de_pin, now_us);
    last_dxl_cycle_ = 0;

    esc::EscConfig ec = cfg.esc;
    esc::apply_vehicle(ec, vehicle_);
    ok &= esc_.begin(ec, io.reset_cause, now_us);

    mav::NodeConfig nc;
    for (int j = 0; j < 2; ++j) {
        nc.joint_min[j] = vehicle_.joint_min[j];
        nc.joint_max[j] = vehicle_.joint_max[j];
    }
    param_load_ = static_cast<uint8_t>(node_.init(io.storage, nc, now_us));
    watchdog_reset_ = io.reset_cause == esc::ResetCause::Watchdog;
    radio_link_ = companion_link_ = nullptr;
    for (int k = 0; k < io.n_links && k < mav::Node::kMaxLinks; ++k) {
        if (io.links[k] == nullptr) continue;
        ok &= node_.add_link(io.links[k], io.link_kinds[k], static_cast<uint8_t>(k), now_us) >= 0;
        if (io.link_kinds[k] == mav::LinkKind::Radio) radio_link_ = io.links[k];
        if (io.link_kinds[k] == mav::LinkKind::Companion) companion_link_ = io.links[k];
    }
    vin_ = mav::VehicleInputs{};
    for (int j = 0; j < 2; ++j) node_joint_seen_[j] = node_.outputs().joint_target[j];
    land_speed_ = cfg.land_speed;
    apply_params();  // what the node loaded from storage (or the defaults)
    begin_calibration(now_us);

    // the set-up's bus traffic took time: the schedule starts after it
    next_imu_us_ = next_control_us_ = next_mag_us_ = next_baro_us_ = hal::micros();
    last_mag_t_ = last_baro_t_ = 0;
    setup_ok_ = ok;
    // the boot report once the sensors had time to be probed and configured
    boot_report_due_us_ = hal::micros() + kBootReportDelayUs;
    boot_reported_ = false;
    hal::debug_write(ok ? "aerohook: flight application ready\n" : "aerohook: flight application set-up FAILED\n");
    return ok;
}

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

void FlightApp::set_external_state(const double xi[AH_NQ], const double nu[AH_NV])
{
    for (int i = 0; i < AH_NQ; ++i) ext_xi_[i] = xi[i];
    for (int i = 0; i < AH_NV; ++i) ext_nu_[i] = nu[i];
}

void FlightApp::set_feedforward(int ff_bits)
{
    // through the parameter: a ground station reading UAM_FF sees what flies
    (void)node_.set_param_int(AH_PARAM_UAM_FF, ff_bits & (AH_UAM_FF_BASE | AH_UAM_FF_JOINT));
    apply_params();
}

// The tunables map one to one onto the C structs (params.toml names the field of each).
// Fields without a parameter (mass, inertia, limits, integrator clamps) keep what
// ah_uam_init / ah_est_default_params set up.
void FlightApp::apply_params()
{
    params_seen_ = node_.params_generation();
    apply_vehicle_params();  // first: a new rotor model sets the controller up again
    apply_cal_params();
    ah_ctrl_gains_t gd;
    ah_arm_gains_t ad;
    ah_est_params_t ed;
    // the compiled-in defaults the parameter defaults were written from
    if (ah_ctrl_default_gains(&vehicle_, &gd) != AH_OK || ah_arm_default_gains(&vehicle_, &ad) != AH_OK) return;
    ah_est_default_params(&vehicle_, &ed);
    const mav::Params &pr = node_.params();

    ah_ctrl_gains_t &g = ctrl_.base;
    for (int i = 0; i < 3; ++i) {
        const bool rp = i < 2;  // roll and pitch share one parameter, yaw has its own
        g.att_p[i] = param_value(pr.f(rp ? AH_PARAM_ATT_P_RP : AH_PARAM_ATT_P_Y), gd.att_p[i]);
        g.rate_p[i] = param_value(pr.f(rp ? AH_PARAM_RATE_P_RP : AH_PARAM_RATE_P_Y), gd.rate_p[i]);
        g.rate_i[i] = param_value(pr.f(rp ? AH_PARAM_RATE_I_RP : AH_PARAM_RATE_I_Y), gd.rate_i[i]);
        g.rate_d[i] = param_value(pr.f(rp ? AH_PARAM_RATE_D_RP : AH_PARAM_RATE_D_Y), gd.rate_d[i]);
        g.rate_max[i] = param_value(pr.f(rp ? AH_PARAM_RATE_MAX_RP : AH_PARAM_RATE_MAX_Y), gd.rate_max[i]);
        g.pos_p[i] = param_value(pr.f(rp ? AH_PARAM_POS_P_XY : AH_PARAM_POS_P_Z), gd.pos_p[i]);
        g.vel_p[i] = param_value(pr.f(rp ? AH_PARAM_VEL_P_XY : AH_PARAM_VEL_P_Z), gd.vel_p[i]);
        g.vel_i[i] = param_value(pr.f(rp ? AH_PARAM_VEL_I_XY : AH_PARAM_VEL_I_Z), gd.vel_i[i]);
    }
    g.vel_max_xy = param_value(pr.f(AH_PARAM_VEL_MAX_XY), gd.vel_max_xy);
    g.vel_max_z = param_value(pr.f(AH_PARAM_VEL_MAX_Z), gd.vel_max_z);
    g.acc_max_xy = param_value(pr.f(AH_PARAM_ACC_MAX_XY), gd.acc_max_xy);
    {
        const float tilt_deg = pr.f(AH_PARAM_TILT_MAX);  // degrees for the operator, radians inside
        g.tilt_max = static_cast<float>(gd.tilt_max * (180.0 / kPi)) == tilt_deg ? gd.tilt_max
                                                                                 : tilt_deg * (kPi / 180.0);
    }

    ah_arm_gains_t &a = ctrl_.arm;
    for (int j = 0; j < AH_NUM_JOINTS; ++j) {
        a.kp[j] = param_value(pr.f(AH_PARAM_JNT_KP), ad.kp[j]);
        a.kd[j] = param_value(pr.f(AH_PARAM_JNT_KD), ad.kd[j]);
        a.ki[j] = param_value(pr.f(AH_PARAM_JNT_KI), ad.ki[j]);
        a.vel_max[j] = param_value(pr.f(AH_PARAM_JNT_VEL_MAX), ad.vel_max[j]);
        a.acc_max[j] = param_value(pr.f(AH_PARAM_JNT_ACC_MAX), ad.acc_max[j]);
    }
    ctrl_.ff = pr.i(AH_PARAM_UAM_FF) & (AH_UAM_FF_BASE | AH_UAM_FF_JOINT);

    // armed throttle range: the allocation keeps every rotor inside it, and the
    // position loop's collective ceiling follows the upper end (thrust ~ u^2, eq 3.24)
    // so its anti-windup sees the limit the rotors really have
    const double u_min = pr.f(AH_PARAM_ESC_THR_MIN), u_max = pr.f(AH_PARAM_ESC_THR_MAX);
    if (u_min >= 0.0 && u_min < u_max && u_max <= 100.0) {  // the table's ranges make it so
        ctrl_.alloc.u_min = u_min;
        ctrl_.alloc.u_max = u_max;
        g.thrust_max = gd.thrust_max * (u_max / 100.0) * (u_max / 100.0);
    }

    est_p_.cam_pos_sigma = param_value(pr.f(AH_PARAM_EST_CAM_STD), ed.cam_pos_sigma);
    est_p_.cam_att_sigma = param_value(pr.f(AH_PARAM_EST_CAM_ATT_STD), ed.cam_att_sigma);
    land_speed_ = param_value(pr.f(AH_PARAM_LAND_SPEED), cfg_.land_speed);
    mission_.set_land_speed(land_speed_);  // the mission's landings descend like LAND mode
}

void FlightApp::count(int rc)
{
    if (rc == AH_EST_GATED) ++cnt_.est_gated;
    else if (rc < 0) ++cnt_.est_invalid;
}

void FlightApp::run()
{
    const uint32_t start = hal::micros();
    if (!due(start, next_imu_us_)) return;
    if (start - next_imu_us_ >= cfg_.rates.imu_us) {
        ++cnt_.late_passes;
        next_imu_us_ = start;  // resynchronise instead of running a burst of passes
    }
    next_imu_us_ += cfg_.rates.imu_us;
    ++cnt_.passes;

    imu_task(start);
    aiding_task(hal::micros());
    dxl_task(hal::micros());
    if (due(start, next_control_us_)) {
        next_control_us_ += cfg_.rates.control_us;
        if (!due(next_control_us_, start)) next_control_us_ = start + cfg_.rates.control_us;
        control_task(hal::micros());
    }
    esc_.update(hal::micros());
    mavlink_task(hal::micros());
}

void FlightApp::imu_task(uint32_t now_us)
{
    hub_.update();
    const sensors::HubOutput &o = hub_.output();
    if (!o.imu_fresh) return;
    ++cnt_.imu_samples;
    double dt = cfg_.rates.imu_us * 1e-6;
    if (have_predict_) {
        const double gap = static_cast<uint32_t>(o.imu.t_us - last_predict_us_) * 1e-6;
        // after an outage one nominal step, not one huge one (the estimator caps dt anyway)
        if (gap > 0.0 && gap <= est_p_.dt_max) dt = gap;
    }
    double gyro[3], accel[3];
    correct_imu(o.imu.gyro, o.imu.accel, gyro, accel);  // CAL_GYR_* / CAL_ACC_* offsets
    calibration_imu(o.imu.gyro, o.imu.accel, gyro, now_us);
    const int rc = ah_est_predict(&est_, &est_p_, gyro, accel, dt);
    if (rc == AH_OK) {
        ++cnt_.predicts;
        last_predict_us_ = o.imu.t_us;
        have_predict_ = true;
    } else {
        ++cnt_.predict_rejected;
    }
}

void FlightApp::aiding_task(uint32_t now_us)
{
    const sensors::HubOutput &o = hub_.output();
    if (due(now_us, next_mag_us_) && o.mag_sel.active != sensors::Source::none && o.mag.t_us != last_mag_t_) {
        next_mag_us_ = now_us + cfg_.rates.mag_us;
        last_mag_t_ = o.mag.t_us;
        precal_.add_mag(o.mag.field, now_us);  // a running collection takes the raw field
        double field[3];
        correct_mag(o.mag.field, field);  // CAL_MAG_*: soft_iron (raw - offset)
        const int rc = ah_est_update_mag(&est_, &est_p_, field);
        if (rc == AH_OK) ++cnt_.mag_updates;
        count(rc);
    }
    if (due(now_us, next_baro_us_) && o.baro_sel.active != sensors::Source::none && o.baro.t_us != last_baro_t_ &&
        o.baro.pressure_pa > 0.0) {
        next_baro_us_ = now_us + cfg_.rates.baro_us;
        last_baro_t_ = o.baro.t_us;
        const int rc = ah_est_update_baro(&est_, &est_p_, pressure_altitude(o.baro.pressure_pa, cfg_.sea_level_pa));
        if (rc == AH_OK) ++cnt_.baro_updates;
        count(rc);
    }
}

void FlightApp::dxl_task(uint32_t now_us)
{
    servo_bus_.step(now_us, node_, esc_.armed());
    if (chain_.phase() != dxl::ChainPhase::Running || chain_.cycles() == last_dxl_cycle_) return;
    last_dxl_cycle_ = chain_.cycles();
    const dxl::JointState &a = chain_.joint(0), &b = chain_.joint(1);
    if (!(a.healthy && b.healthy)) return;
    const double th[2] = {a.position_rad, b.position_rad};
    const double thd[2] = {a.velocity_rad_s, b.velocity_rad_s};
    const int rc = ah_est_update_encoders(&est_, &est_p_, th, thd);
    if (rc == AH_OK) ++cnt_.encoder_updates;
    count(rc);
}

void FlightApp::current_state(double xi[AH_NQ], double nu[AH_NV]) const
{
    if (source_ == StateSource::External) {
        for (int i = 0; i < AH_NQ; ++i) xi[i] = ext_xi_[i];
        for (int i = 0; i < AH_NV; ++i) nu[i] = ext_nu_[i];
        return;
    }
    for (int i = 0; i < 3; ++i) {
        xi[i] = est_.x[AH_EST_POS + i];
        nu[i] = est_.x[AH_EST_VEL + i];
        nu[3 + i] = est_.omega_hat[i];
    }
    for (int i = 0; i < 4; ++i) xi[3 + i] = est_.q[i];
    for (int j = 0; j < 2; ++j) {
        xi[7 + j] = est_.x[AH_EST_TH + j];
        nu[6 + j] = est_.x[AH_EST_THD + j];
    }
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
        // (ground contact from the estimator-independent land detector: low thrust, no
        // vertical acceleration, still; a failed estimate that reads "down" in the air cuts nothing)
        const bool still = land_det_.landed() && !diag_.airborne && std::fabs(nu[2]) < kLandStillVz;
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
    if (armed && safety_control(now_us, u)) {  // failsafe: the levelled open-loop descent flies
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
    esc_.set_throttle(u, now_us);
    // the controller's currents: eq 4.5 inverted with friction compensated and the
    // current clamp applied (ah_arm_current); the torque alone would lose the friction
    // compensation and the joints would crawl behind their reference
    for (uint8_t j = 0; j < AH_NUM_JOINTS; ++j) chain_.set_current(j, amps[j], now_us);

    for (int i = 0; i < AH_NQ; ++i) diag_.xi[i] = xi[i];
    for (int i = 0; i < AH_NV; ++i) diag_.nu[i] = nu[i];
    for (int k = 0; k < esc::kNumMotors; ++k) diag_.throttle_cmd[k] = u[k];
    for (int j = 0; j < AH_NUM_JOINTS; ++j) diag_.joint_torque_cmd[j] = tau[j];
    diag_.airborne = armed && xi[2] - arm_z_ > cfg_.airborne_height;
}

void FlightApp::report_boot()
{
    boot_reported_ = true;
    BootFacts f;
    f.lsm6dsox = hub_.lsm().health().online;
    f.mpu6050 = hub_.mpu().health().online;
    f.lis3mdl = hub_.lis().health().online;
    f.gy87_mag_is_qmc = hub_.output().gy87_mag == sensors::Gy87Mag::qmc5883l;
    f.gy87_mag = f.gy87_mag_is_qmc ? hub_.qmc().health().online : hub_.hmc().health().online;
    f.bmp388 = hub_.bmp388().health().online;
    f.bmp180 = hub_.bmp180().health().online;
    f.param_load = param_load_;
    f.radio_baud = radio_link_ != nullptr ? radio_link_->baud() : 0;
    f.companion_baud = companion_link_ != nullptr ? companion_link_->baud() : 0;
    f.watchdog_reset = watchdog_reset_;
    f.setup_ok = setup_ok_;
    char lines[kBootLines][kBootLineChars];
    const int n = boot_report(f, lines, kBootLines);
    for (int i = 0; i < n; ++i) {
        hal::debug_write(lines[i]);
        hal::debug_write("\n");
        node_.statustext(MAV_SEVERITY_INFO, lines[i]);
    }
}

void FlightApp::mavlink_task(uint32_t now_us)
{
    if (!boot_reported_ && due(now_us, boot_report_due_us_)) report_boot();
    const sensors::HubOutput &o = hub_.output();
    mav::VehicleInputs &in = vin_;
    in.sensors.present = in.sensors.enabled = kSensorBits;
    uint32_t healthy = 0;
    if (o.imu_sel.active != sensors::Source::none)
        healthy |= MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_3D_ACCEL;
    if (o.mag_sel.active != sensors::Source::none) healthy |= MAV_SYS_STATUS_SENSOR_3D_MAG;
    if (o.baro_sel.active != sensors::Source::none) healthy |= MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE;
    if (esc_.forced_min() != esc::ForcedMin::NotConfigured) healthy |= MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS;
    in.sensors.healthy = healthy;
    in.sensors.i2c_errors = in.sensors.i2c_bus_stuck = 0;
    for (int k = 0; k < n_buses_; ++k) {
        in.sensors.i2c_errors += buses_[k]->counters().errors();
        in.sensors.i2c_bus_stuck += buses_[k]->counters().bus_stuck;
    }

    for (int i = 0; i < 3; ++i) {
        diag_.pos_std[i] = std::sqrt(est_.P[(AH_EST_POS + i) * AH_EST_N + AH_EST_POS + i]);
        diag_.att_std[i] = std::sqrt(est_.P[(AH_EST_ATT + i) * AH_EST_N + AH_EST_ATT + i]);
    }
    bool conv = cnt_.predicts > 200;
    bool finite = true;
    for (int i = 0; i < 3; ++i) {
        conv = conv && diag_.pos_std[i] < cfg_.converged_pos_std && diag_.att_std[i] < cfg_.converged_att_std;
        finite = finite && std::isfinite(est_.x[AH_EST_POS + i]) && std::isfinite(diag_.pos_std[i]);
    }
    diag_.converged = conv && finite;
    mav::EstimatorStatus &es = in.estimator;
    es.time_us = now_us;
    es.converged = diag_.converged;
    es.diverged = !finite;
    // AH_EST_CAMERA_FUSED: a camera pose was fused within the last second (the estimator's
    // CAM_TIMEOUT fault bit latches, so a camera that starts late would never be reported)
    es.camera_fused = cnt_.camera_updates > 0 && est_.time - est_.camera_time <= 1.0;
    double xi[AH_NQ], nu[AH_NV];
    current_state(xi, nu);
    for (int i = 0; i < 4; ++i) es.q[i] = xi[3 + i];
    for (int i = 0; i < 3; ++i) {
        es.pos[i] = xi[i];
        es.vel[i] = nu[i];
        es.omega[i] = nu[3 + i];
        es.pos_std[i] = diag_.pos_std[i];
        es.att_std[i] = diag_.att_std[i];
    }
    // PX4-style test ratio of the latest camera frame: NIS over its gate (> 1 fails)
    es.innovation_ratio = (est_p_.gating && est_p_.gate_camera > 0.0)
                              ? est_.stats[AH_EST_CAMERA].last_nis / est_p_.gate_camera
                              : 0.0;
    {
        // a new camera frame (accepted or gated) shifts its ratio into the window
        const ah_est_sensor_stats_t &cs = est_.stats[AH_EST_CAMERA];
        const uint32_t frames = cs.accepted + cs.gated;
        if (frames != cam_frames_seen_) {
            cam_frames_seen_ = frames;
            for (int k = kRatioFrames - 1; k > 0; --k) cam_ratio_[k] = cam_ratio_[k - 1];
            cam_ratio_[0] = es.innovation_ratio;
        }
        double lo = cam_ratio_[0];
        for (int k = 1; k < kRatioFrames; ++k) lo = cam_ratio_[k] < lo ? cam_ratio_[k] : lo;
        es.sustained_ratio = frames >= static_cast<uint32_t>(kRatioFrames) ? lo : 0.0;
    }

    in.battery.valid = battery_v_ > 0.0;
    in.battery.voltage_v = static_cast<float>(battery_v_);
    in.imu.time_us = o.imu.t_us;
    for (int i = 0; i < 3; ++i) {
        in.imu.accel[i] = o.imu.accel[i];
        in.imu.gyro[i] = o.imu.gyro[i];
        in.imu.mag[i] = o.mag.field[i] * 1e4;  // T -> gauss
    }
    in.imu.temperature_c = o.imu.temp_c;
    in.baro.pressure_hpa = o.baro.pressure_pa * 0.01;
    in.baro.temperature_c = o.baro.temp_c;
    in.joints.torque_enabled = 0;
    in.joints.health = 0;
    for (uint8_t j = 0; j < 2; ++j) {
        const dxl::JointState &js = chain_.joint(j);
        in.joints.position[j] = js.position_rad;
        in.joints.velocity[j] = js.velocity_rad_s;
        in.joints.effort[j] = js.torque_nm;
        if (chain_.phase() == dxl::ChainPhase::Running) in.joints.torque_enabled |= static_cast<uint8_t>(1u << j);
        if (js.healthy && js.hardware_error == 0) in.joints.health |= static_cast<uint8_t>(1u << j);
    }
    in.joints.bus_status = static_cast<uint8_t>(servo_bus_.status());
    in.joints.found_baud = servo_bus_.found_baud();
    in.joints.found_id = servo_bus_.found_id();
    for (uint8_t k = 0; k < esc::kNumMotors; ++k) {
        in.esc_pulse_us[k] = static_cast<uint16_t>(std::lround(esc_.pulse_us(k)));
        diag_.pulse_us[k] = esc_.pulse_us(k);
    }
    in.throttle_pct = 0.0;  // no pilot stick: the mission commands positions
    in.airborne = diag_.airborne;

    in.mission_loaded = mission_loaded_;
    in.mission_active = mission_.phase() != mission::Phase::Idle && mission_.phase() != mission::Phase::Done;

    in.esc_reset_lockout = esc_.reset_lockout();
    calibration_task(now_us);  // sets in.calibrating, in.gyro_bias_pending
    in.motor_test_active = motor_test_ != 0;
    in.servo_passthrough = servo_bus_.passthrough();
    safety_inputs(now_us, in);
    node_.update(now_us, in);
    if (node_.params_generation() != params_seen_) apply_params();  // a PARAM_SET was accepted
    mission_commands(now_us);

    mav::CommandOutputs &cmd = node_.outputs_mut();
    if (cmd.clear_esc_reset_lockout) {  // a force-arm after a watchdog reset (Node::try_arm)
        cmd.clear_esc_reset_lockout = false;
        esc_.clear_reset_lockout();
    }
    motor_test_task(now_us);
    const bool esc_on = cmd.armed || motor_test_ != 0;
    if (esc_on != esc_.armed()) esc_.arm(esc_on, now_us);
    if (cmd.camera.fresh) {
        cmd.camera.fresh = false;
        // age from the sender's timestamp when it is on our clock (SITL; TIMESYNC on the Pi)
        const double age = static_cast<int32_t>(now_us - static_cast<uint32_t>(cmd.camera.time_us)) * 1e-6;
        const int rc = ah_est_update_body_pose(&est_, &est_p_, cmd.camera.pos, cmd.camera.q,
                                               age >= 0.0 && age <= est_p_.cam_max_age ? age : 0.0);
        if (rc == AH_OK) ++cnt_.camera_updates;
        count(rc);
    }
    if (cmd.joint_target[0] != node_joint_seen_[0] || cmd.joint_target[1] != node_joint_seen_[1]) {
        // a new joint target from the ground station
        for (int j = 0; j < 2; ++j) sp_.joint_target[j] = node_joint_seen_[j] = cmd.joint_target[j];
    }
    diag_.armed = esc_.armed();
    diag_.mode = cmd.mode;
    diag_.failsafe = node_.failsafe_active();
    diag_.fs_action = cmd.fs_action;
    diag_.esc_forced_min = static_cast<uint8_t>(esc_.forced_min());
    diag_.chain_phase = static_cast<uint8_t>(chain_.phase());
    diag_.est_faults = est_.faults;
    diag_.mission_phase = static_cast<uint8_t>(mission_.phase());
    diag_.mission_abort = static_cast<uint8_t>(mission_.output().abort);
    diag_.mission_loaded = mission_loaded_;
    diag_.mission_success = mission_.output().success;
}

// ------------------------------------------------------------------ mission
void FlightApp::mission_input(const double xi[AH_NQ], const double nu[AH_NV], uint32_t now_us, mission::Input &in)
{
    if (!mission_clock_init_) {
        mission_clock_us_ = 1;
        mission_clock_init_ = true;
    } else {
        mission_clock_us_ += static_cast<uint32_t>(now_us - mission_last_us_);
    }
    mission_last_us_ = now_us;
    in.now_us = mission_clock_us_;
    bool finite = true;
    for (int i = 0; i < 3; ++i) {
        in.pos[i] = xi[i];
        in.vel[i] = nu[i];
        finite = finite && std::isfinite(xi[i]) && std::isfinite(nu[i]);
    }
    in.joints[0] = xi[7];
    in.joints[1] = xi[8];
    const uint8_t fs = node_.failsafe_active();
    const mission::Health health = mission_health(xi, nu);
    in.est_ok = finite && health != mission::Health::Lost;
    in.degraded = health == mission::Health::Degraded;
    in.link_ok = !(fs & (mav::kFsGcsHold | mav::kFsGcsLand));
    // the supported mass is T_z / f_Wz (mission/load_detector.h): the collective thrust's
    // vertical share of the last control step here, f_Wz from the IMU in mission_sense
    const double qx = xi[4], qy = xi[5];
    in.thrust_z = have_control_ ? diag_.ctrl.wrench[0] * (1.0 - 2.0 * (qx * qx + qy * qy)) : NAN;
    in.accel_z = 0.0;
    in.load_flag = -1;
    mission_sense(xi, in);  // measured f_Wz, joint-2 torque, the land detector
}

// The node has decoded / ACKed them; the mission rules decide the rest.
void FlightApp::mission_commands(uint32_t now_us)
{
    mav::CommandOutputs &cmd = node_.outputs_mut();
    if (cmd.mission.fresh) {
        cmd.mission.fresh = false;
        const mav::MissionUpload &u = cmd.mission;
        mission::Description d = mission_desc_;
        for (int k = 0; k < 3; ++k) {
            d.pallet[k] = u.pallet[k];
            d.place[k] = u.place[k];
        }
        d.pallet_yaw = u.pallet_yaw;
        d.cruise_alt = u.cruise_alt;
        d.carry_alt = u.carry_alt;
        const mission::Description defaults{};
        // exactly 0 asks for the default; anything else (negative, NaN) goes to the checks
        d.pallet_mass = u.pallet_mass == 0.0 ? defaults.pallet_mass : u.pallet_mass;
        d.speed_xy = u.speed_xy == 0.0 ? defaults.speed_xy : u.speed_xy;
        const bool running = mission_.phase() != mission::Phase::Idle && mission_.phase() != mission::Phase::Done;
        if (running) {
            node_.statustext(MAV_SEVERITY_WARNING, "Mission refused: one is running");
        } else if (!mission::Mission::valid(d)) {
            // the previous description is dropped too: a start must never fly an older
            // mission than the one the operator last sent
            mission_loaded_ = false;
            node_.statustext(MAV_SEVERITY_WARNING, "Mission refused: invalid description");
            report_mission(now_us);
        } else {
            mission_desc_ = d;
            mission_loaded_ = true;
            node_.statustext(MAV_SEVERITY_INFO, "Mission accepted");
            report_mission(now_us);
        }
    }
    if (cmd.mission_cmd == mav::MissionCommand::None) return;
    const mav::MissionCommand c = cmd.mission_cmd;
    cmd.mission_cmd = mav::MissionCommand::None;
    if (c == mav::MissionCommand::Abort) {
        mission_.abort_command();
        return;
    }
    double xi[AH_NQ], nu[AH_NV];
    current_state(xi, nu);
    mission::Input in;
    mission_input(xi, nu, now_us, in);
    const mission::Description d = seen_or_planned_pallet(cmd.seen_pallet, now_us);
    const mission::StartResult r = mission_.start(d, in);
    seen_pallet_said_ = false;
    if (r != mission::StartResult::Ok) {
        node_.statustext(MAV_SEVERITY_WARNING, r == mission::StartResult::Busy ? "Mission start failed: busy"
                                               : r == mission::StartResult::BadDescription
                                                   ? "Mission start failed: description"
                                                   : "Mission start failed: estimate or link");
    }
}

// The pallet the mission flies to: the camera's (LANDING_TARGET within the last second, within
// kSeenPalletMaxOffset of the plan: a marker that far off is another object) or the plan's;
// a STATUSTEXT says which.
mission::Description FlightApp::seen_or_planned_pallet(const mav::SeenPallet &sp, uint32_t now_us)
{
    constexpr double kSeenPalletMaxOffset = 1.0;  // [m]
    constexpr double kPi = 3.14159265358979323846;
    mission::Description d = mission_desc_;
    const double dx = sp.pos[0] - d.pallet[0], dy = sp.pos[1] - d.pallet[1];
    if (!sp.valid || now_us - sp.time_us > 1000000u || dx * dx + dy * dy > kSeenPalletMaxOffset * kSeenPalletMaxOffset) {
        node_.statustext(MAV_SEVERITY_INFO, "Mission pallet: plan");
        return d;
    }
    d.pallet[0] = sp.pos[0];
    d.pallet[1] = sp.pos[1];
    // the loop spans x_P: a pallet turned by pi is the same pallet, keep the heading near the plan's
    double dyaw = std::remainder(sp.yaw - d.pallet_yaw, 2.0 * kPi);
    if (dyaw > kPi / 2) dyaw -= kPi;
    if (dyaw < -kPi / 2) dyaw += kPi;
    d.pallet_yaw += dyaw;
    mav::TextBuf t;
    t.add("Mission pallet: camera, moved ").add_num(std::sqrt(dx * dx + dy * dy) * 100.0, 0).add(" cm");
    node_.statustext(MAV_SEVERITY_INFO, t.c_str());
    return d;
}

void FlightApp::report_mission(uint32_t now_us)
{
    const mission::Output &o = mission_.output();
    mav::MissionStatus s;
    s.phase = static_cast<uint8_t>(o.phase);
    s.abort_cause = static_cast<uint8_t>(o.abort);
    s.flags = static_cast<uint8_t>((mission_loaded_ ? 1u : 0u) | (o.loaded ? 2u : 0u) | (o.success ? 4u : 0u));
    s.load_mass = static_cast<float>(o.load_mass);
    node_.report_mission(s);
    mission_report_us_ = now_us;
}

// One mission step at the control rate; true while the mission owns the setpoint.
bool FlightApp::mission_step(const double xi[AH_NQ], const double nu[AH_NV], bool armed, uint32_t now_us)
{
    const mission::Phase before = mission_.phase();
    const bool active = before != mission::Phase::Idle && before != mission::Phase::Done;
    if (active && (!armed || node_.outputs().mode == AH_MODE_LAND)) mission_.abort_command();
    mission::Input in;
    mission_input(xi, nu, now_us, in);
    mission_observe(now_us, in);  // the camera's pallet re-plans the approach
    const mission::Output &o = mission_.step(in);
    if (o.phase != mission_seen_) {
        if (o.phase == mission::Phase::AbortHold) {
            mav::TextBuf t;
            t.add("Mission abort: ").add(mission::abort_name(o.abort));
            node_.statustext(MAV_SEVERITY_WARNING, t.c_str());
        }
        mav::TextBuf t;
        t.add("Mission: ").add(mission::phase_name(o.phase));
        node_.statustext(o.phase == mission::Phase::AbortHold ? MAV_SEVERITY_WARNING : MAV_SEVERITY_INFO, t.c_str());
        if (o.phase == mission::Phase::Done) {
            node_.statustext(o.success ? MAV_SEVERITY_INFO : MAV_SEVERITY_WARNING,
                             o.success ? "Mission result: success" : "Mission result: failed");
        }
        mission_seen_ = o.phase;
        report_mission(now_us);
    } else if (active && now_us - mission_report_us_ >= 1000000u) {
        report_mission(now_us);  // 1 Hz while flying: a ground station that joins late sees it too
    }
    if (o.phase == mission::Phase::Idle || o.phase == mission::Phase::Done) {
        if (active) {
            // landed: motors off, and nothing left that would lift it again
            for (int i = 0; i < 3; ++i) {
                sp_.p[i] = xi[i];
                sp_.v[i] = sp_.a[i] = 0.0;
            }
            node_.disarm("mission landed");
        }
        return false;
    }
    for (int i = 0; i < 3; ++i) {
        sp_.p[i] = o.pos[i];
        sp_.v[i] = o.vel[i];
        sp_.a[i] = 0.0;
    }
    // the mission's short moves clear of the pallet after the fault (relative to the
    // estimate where it stood) are flown; nothing farther from the estimate is
    const double ox = o.pos[0] - xi[0], oy = o.pos[1] - xi[1];
    const bool near_estimate = in.est_ok && o.phase == mission::Phase::AbortLand && ox * ox + oy * oy < 0.25;
    if ((o.abort == mission::Abort::EstimatorFault || !in.est_ok) && !near_estimate) {
        // the horizontal position estimate is drifting: chasing it would tilt the
        // vehicle; damp only the (once-integrated, slower-drifting) horizontal velocity
        // and let the mission's descent run on the barometer-aided height
        for (int i = 0; i < 2; ++i) {
            sp_.p[i] = xi[i];
            sp_.v[i] = 0.0;
        }
    }
    sp_.yaw = o.yaw;
    for (int j = 0; j < AH_NUM_JOINTS; ++j) sp_.joint_target[j] = o.joints[j];
    return true;
}

}  // namespace ah::app
