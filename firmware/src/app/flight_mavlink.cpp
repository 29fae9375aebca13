// flight_mavlink.cpp — the MAVLink phase of a FlightApp pass: what the vehicle
// knows goes to the node (VehicleInputs), the node's commands come back (arming,
// modes, parameters, joint targets, calibration and motor-test requests).
#include "app/flight_app.h"

#include <cmath>

#include "app/flight_app_internal.h"
#include "hal/hal.h"
#include "mavlink/text.h"

namespace ah::app {

void FlightApp::mavlink_task(uint32_t now_us)
{
    if (!boot_reported_ && due(now_us, boot_report_due_us_)) report_boot();
    const sensors::HubOutput &o = hub_.output();
    mav::VehicleInputs &in = vin_;
    // the first gyro / accelerometer: the IMU in use; the second: the redundant one (the
    // other chip), present once both have answered since boot, healthy while it answers and is
    // not stuck (the hub's verdict): a GCS sees the redundancy a failover spent
    in.sensors.present = in.sensors.enabled = kSensorBits | (imu_seen_ == 3 ? kSensorBits2 : 0u);
    uint32_t healthy = 0;
    if (o.imu_sel.active != sensors::Source::none)
        healthy |= MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_3D_ACCEL;
    if (o.imu_sel.active == sensors::Source::fallback ? o.lsm_ok : o.mpu_ok) healthy |= kSensorBits2;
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
    camera_task(now_us);  // the frame at its exposure time (flight_estimator_inputs.cpp)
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

}  // namespace ah::app
