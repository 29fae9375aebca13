// flight_app.cpp — set-up and the scheduler of the flight application (see
// flight_app.h for the task list). The phases of one pass are in their own files:
// flight_sensors.cpp (IMU and servo-bus reads), flight_estimation.cpp (aiding
// updates, the state the controller sees), flight_control.cpp (setpoints and the
// controller), flight_outputs.cpp (ESC and servo goals), flight_mavlink.cpp (the
// node exchange), flight_mission.cpp, flight_safety.cpp (failsafes) and
// flight_app_cal.cpp (calibration).
#include "app/flight_app.h"

#include <cmath>

#include "aerohook/ah_kinematics.h"
#include "app/flight_app_internal.h"
#include "app/vehicle_default.h"
#include "hal/hal.h"
#include "mavlink/text.h"
#include "hal/flashmem.h"

namespace ah::app {

namespace {

// Hook below the base CoM with the arm hanging (theta = 0): where the mission puts the
// base over the loop. Falls back to the mission's default when the model refuses.
AH_FLASHMEM double hanging_hook_drop(const ah_vehicle_t &v, double fallback)
{
    const double xi[AH_NQ] = {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    ah_kin_t k;
    if (ah_kinematics(&v, xi, &k) != AH_OK || !(k.hook_W[2] < 0.0)) return fallback;
    return -k.hook_W[2];
}

}  // namespace

AH_FLASHMEM bool FlightApp::setup(const AppIo &io, const AppConfig &cfg, uint32_t now_us)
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
    estimator_reset();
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

// The tunables map one to one onto the C structs (params.toml names the field of each).
// Fields without a parameter (mass, inertia, limits, integrator clamps) keep what
// ah_uam_init / ah_est_default_params set up.
AH_FLASHMEM void FlightApp::apply_params()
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
    {
        const int32_t div = pr.i(AH_PARAM_EST_PRED_DIV);  // the table's range keeps it 1..8
        est_p_.predict_div = div >= 1 ? static_cast<int>(div) : ed.predict_div;
    }
    land_speed_ = param_value(pr.f(AH_PARAM_LAND_SPEED), cfg_.land_speed);
    mission_.set_land_speed(land_speed_);  // the mission's landings descend like LAND mode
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

AH_FLASHMEM void FlightApp::report_boot()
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

}  // namespace ah::app
