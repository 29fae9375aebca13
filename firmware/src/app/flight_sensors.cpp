// flight_sensors.cpp — the sensor phase of a FlightApp pass: the sensor hub's IMU
// sample (offsets applied) into the estimator's IMU accumulator and, every
// EST_PRED_DIV samples or control step, its time update; the servo bus's joint
// readings into its encoder update.
#include "app/flight_app.h"
#include "app/flight_app_internal.h"

namespace ah::app {

void FlightApp::imu_task(uint32_t now_us)
{
    hub_.update();
    imu_states_report();
    const sensors::HubOutput &o = hub_.output();
    if (o.imu_fresh) imu_sample(o, now_us);
    // the time update every EST_PRED_DIV samples and at every control step: the 500 Hz
    // controller always flies on an estimate propagated through the newest sample
    if (est_.acc.n > 0 && (est_.acc.n >= est_p_.predict_div || due(now_us, next_control_us_))) time_update();
}

// Every sample at the IMU rate: its checks, the stuck detector and the bias-corrected
// rate (omega_hat, read at 1 kHz) run in ah_est_imu_add; the sample joins the delta
// angle and delta velocity of the next time update.
void FlightApp::imu_sample(const sensors::HubOutput &o, uint32_t now_us)
{
    ++cnt_.imu_samples;
    double dt = cfg_.rates.imu_us * 1e-6;
    if (have_predict_) {
        const double gap = static_cast<uint32_t>(o.imu.t_us - last_imu_us_) * 1e-6;
        // after an outage one nominal step, not one huge one (the estimator caps dt anyway)
        if (gap > 0.0 && gap <= est_p_.dt_max) dt = gap;
    }
    double gyro[3], accel[3];
    correct_imu(o.imu.gyro, o.imu.accel, gyro, accel);  // CAL_GYR_* / CAL_ACC_* offsets
    calibration_imu(o.imu.gyro, o.imu.accel, gyro, now_us);
    const uint8_t source = static_cast<uint8_t>(o.imu_sel.active);
    // the samples of the chip that was flying are propagated before its bias is replaced
    if (source != imu_source_seen_ && est_.acc.n > 0) time_update();
    imu_changeover(source);  // bias carried across an IMU change
    if (est_.acc.T + dt > est_p_.dt_max) time_update();  // never more than the estimator takes at once
    const int rc = ah_est_imu_add(&est_, &est_p_, gyro, accel, dt);
    if (rc == AH_OK) {
        ++cnt_.predicts;
        last_imu_us_ = o.imu.t_us;
        have_predict_ = true;
    } else {
        ++cnt_.predict_rejected;
    }
}

void FlightApp::time_update()
{
    if (ah_est_time_update_hist(&est_, &est_p_, &hist_) == AH_OK) {
        last_predict_us_ = last_imu_us_;  // the estimate now stands at this sample
    } else {
        ++cnt_.predict_rejected;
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

}  // namespace ah::app
