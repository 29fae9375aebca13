// flight_app_cal.cpp — the flight application's calibration side: the identified
// vehicle constants (ROT_*, SRV_*) and sensor calibrations (CAL_*) from the node's
// parameters, the power-on gyro bias (thesis 4.4) and MAV_CMD_PREFLIGHT_CALIBRATION
// (calibration/calibration.h does the arithmetic).
#include <cmath>

#include "app/flight_app.h"
#include "app/vehicle_default.h"
#include "mavlink/text.h"
#include "param_ids.h"
#include "hal/flashmem.h"

namespace ah::app {

namespace {

constexpr uint32_t kCalReportUs = 1000000;  // progress STATUSTEXT period

}  // namespace

// ROT_* and SRV_* replace the compiled-in constants; the controller is set up again
// when they changed (its gains are copied afresh by apply_params right after).
AH_FLASHMEM void FlightApp::apply_vehicle_params()
{
    ah_vehicle_t d;
    ah_vehicle_default(&d);
    const mav::Params &pr = node_.params();
    ah_vehicle_t v = vehicle_;
    v.k_r = param_value(pr.f(AH_PARAM_ROT_KR), d.k_r);           // eq 3.24
    v.k_t = param_value(pr.f(AH_PARAM_ROT_KT), d.k_t);           // eq 3.23
    v.k_tau = param_value(pr.f(AH_PARAM_ROT_KTAU), d.k_tau);     // eq 3.27
    v.servo_km = param_value(pr.f(AH_PARAM_SRV_KM), d.servo_km);  // eq 3.39
    v.servo_iota = param_value(pr.f(AH_PARAM_SRV_IOTA), d.servo_iota);  // eq 4.4
    const bool rotors = v.k_r != vehicle_.k_r || v.k_t != vehicle_.k_t || v.k_tau != vehicle_.k_tau;
    const bool servo = v.servo_km != vehicle_.servo_km || v.servo_iota != vehicle_.servo_iota;
    if (!(rotors || servo) || ah_vehicle_check(&v) != AH_OK) return;
    if (rotors) {
        ah_uam_ctrl_t c = ctrl_;
        if (ah_uam_init(&c, &v) != AH_OK) return;  // keeps the old model when the new one is refused
        ctrl_ = c;
    }
    vehicle_ = v;
    chain_.set_torque_model(v.servo_km, v.servo_iota);
}

AH_FLASHMEM void FlightApp::apply_cal_params()
{
    const mav::Params &pr = node_.params();
    for (int i = 0; i < 3; ++i) {
        cal_gyr_[i] = pr.f(AH_PARAM_CAL_GYR_XOFF + i);
        cal_acc_[i] = pr.f(AH_PARAM_CAL_ACC_XOFF + i);
        cal_mag_off_[i] = pr.f(AH_PARAM_CAL_MAG_XOFF + i);
    }
    const double xx = pr.f(AH_PARAM_CAL_MAG_XX), yy = pr.f(AH_PARAM_CAL_MAG_YY), zz = pr.f(AH_PARAM_CAL_MAG_ZZ);
    const double xy = pr.f(AH_PARAM_CAL_MAG_XY), xz = pr.f(AH_PARAM_CAL_MAG_XZ), yz = pr.f(AH_PARAM_CAL_MAG_YZ);
    const double S[9] = {xx, xy, xz, xy, yy, yz, xz, yz, zz};
    for (int k = 0; k < 9; ++k) cal_mag_S_[k] = S[k];
}

void FlightApp::correct_imu(const double g_raw[3], const double a_raw[3], double g[3], double a[3]) const
{
    for (int i = 0; i < 3; ++i) {
        g[i] = g_raw[i] - cal_gyr_[i];
        a[i] = a_raw[i] - cal_acc_[i];
    }
}

void FlightApp::correct_mag(const double raw[3], double m[3]) const
{
    double d[3];
    for (int i = 0; i < 3; ++i) d[i] = raw[i] - cal_mag_off_[i];
    for (int i = 0; i < 3; ++i) m[i] = cal_mag_S_[3 * i] * d[0] + cal_mag_S_[3 * i + 1] * d[1] + cal_mag_S_[3 * i + 2] * d[2];
}

AH_FLASHMEM void FlightApp::begin_calibration(uint32_t now_us)
{
    gyro_on_.begin(node_.params().i(AH_PARAM_CAL_GYR_AUTO) == 1, cfg_.gyro_bias_window_us, cal::StillLimits{}, now_us);
    cal::PreflightConfig pc;
    pc.gravity = vehicle_.gravity;
    precal_.configure(pc);
    precal_.start(cal::Job::None, now_us);
    cal_report_us_ = now_us;
    gyro_moved_told_ = false;
}

// One IMU sample: the power-on window sees the corrected rates, a running job the raw ones.
void FlightApp::calibration_imu(const double g_raw[3], const double a_raw[3], const double g[3], uint32_t now_us)
{
    if (gyro_on_.add(g, now_us)) {
        if (gyro_on_.done()) {
            // thesis 4.4: the initial estimate of the estimator's gyro bias state
            for (int i = 0; i < 3; ++i) est_.x[AH_EST_BG + i] = gyro_on_.bias()[i];
            const double *b = gyro_on_.bias();
            mav::TextBuf t;
            t.add("Gyro bias mrad/s: ").add_num(b[0] * 1e3, 2).add(" ").add_num(b[1] * 1e3, 2).add(" ")
                .add_num(b[2] * 1e3, 2);
            node_.statustext(MAV_SEVERITY_INFO, t.c_str());
        } else if (!gyro_moved_told_) {
            gyro_moved_told_ = true;
            node_.statustext(MAV_SEVERITY_WARNING, "Gyro bias: vehicle moving, keep it still");
        }
    }
    precal_.add_imu(g_raw, a_raw, now_us);
}

AH_FLASHMEM void FlightApp::store_cal(int first, const double v[3])
{
    for (int i = 0; i < 3; ++i) (void)node_.set_param(first + i, static_cast<float>(v[i]), MAV_PARAM_TYPE_REAL32);
}

// Before the node's update: requests it ACKed last pass, progress, results, arming inputs.
void FlightApp::calibration_task(uint32_t now_us)
{
    mav::CommandOutputs &cmd = node_.outputs_mut();
    if (cmd.calibration_request != 0) {
        const uint8_t r = cmd.calibration_request;
        cmd.calibration_request = 0;
        if (r == 255) {
            precal_.cancel();
            if (esc_.calibration_phase() != esc::CalPhase::Idle) {
                esc_.cancel_calibration(now_us);
                node_.statustext(MAV_SEVERITY_INFO, "ESC calibration cancelled");
            }
        } else if (r == 4) {
            if (esc_.start_calibration(now_us, kEscCalHighUs, kEscCalLowUs)) {
                node_.statustext(MAV_SEVERITY_WARNING, "ESC calibration: PROPS OFF! max pulse for 10 s:");
                node_.statustext(MAV_SEVERITY_WARNING, "connect the battery now, wait for the beeps");
            } else {
                node_.statustext(MAV_SEVERITY_WARNING, "ESC calibration refused (armed or ESC lockout)");
            }
        } else if (!esc_.armed() && !precal_.running()) {
            precal_.start(static_cast<cal::Job>(r), now_us);
            cal_report_us_ = now_us;
            static const char *const kStart[] = {"", "Gyro calibration: keep the vehicle still",
                                                 "Mag calibration: turn the vehicle through every orientation",
                                                 "Level calibration: keep the vehicle level and still"};
            node_.statustext(MAV_SEVERITY_INFO, kStart[r <= 3 ? r : 0]);
        }
    }
    static const char *const kName[] = {"", "Gyro", "Mag", "Level"};
    const char *name = kName[static_cast<int>(precal_.job()) <= 3 ? static_cast<int>(precal_.job()) : 0];
    if (precal_.poll(now_us)) {
        mav::TextBuf t;
        t.add(name).add(" calibration ");
        if (precal_.state() == cal::JobState::Done) {
            const double *v = precal_.result();
            if (precal_.job() == cal::Job::Gyro) store_cal(AH_PARAM_CAL_GYR_XOFF, v);
            if (precal_.job() == cal::Job::Level) store_cal(AH_PARAM_CAL_ACC_XOFF, v);
            if (precal_.job() == cal::Job::Mag) store_cal(AH_PARAM_CAL_MAG_XOFF, v);
            const double s = precal_.job() == cal::Job::Mag ? 1e6 : 1e3;  // uT, or milli-units
            t.add("done: ").add_num(v[0] * s, 2).add(" ").add_num(v[1] * s, 2).add(" ").add_num(v[2] * s, 2);
            static const char *const kUnit[] = {"", " mrad/s", " uT", " mm/s2"};
            t.add(kUnit[static_cast<int>(precal_.job()) <= 3 ? static_cast<int>(precal_.job()) : 0]);
            node_.statustext(MAV_SEVERITY_INFO, t.c_str());
        } else {
            t.add("FAILED: ").add(precal_.failure());
            node_.statustext(MAV_SEVERITY_WARNING, t.c_str());
        }
    } else if (precal_.running() && static_cast<uint32_t>(now_us - cal_report_us_) >= kCalReportUs) {
        cal_report_us_ = now_us;
        mav::TextBuf t;
        t.add(name).add(" calibration: ").add_num(precal_.progress_pct(), 0).add("%");
        node_.statustext(MAV_SEVERITY_INFO, t.c_str());
    }
    const esc::CalPhase ep = esc_.calibration_phase();
    if (ep != esc_cal_seen_) {
        if (ep == esc::CalPhase::Low) node_.statustext(MAV_SEVERITY_INFO, "ESC calibration: min pulse, ESCs confirm");
        if (ep == esc::CalPhase::Idle && esc_cal_seen_ == esc::CalPhase::Low)
            node_.statustext(MAV_SEVERITY_INFO, "ESC calibration done: disconnect the battery");
        esc_cal_seen_ = ep;
    }
    vin_.calibrating = precal_.running() || ep != esc::CalPhase::Idle;
    vin_.gyro_bias_pending = gyro_on_.pending();
}

// The thrust stand's motor test: disarmed only; ends at its deadline, on a stop
// command, or the moment the vehicle arms (the controller owns the motors then).
void FlightApp::motor_test_task(uint32_t now_us)
{
    mav::CommandOutputs &cmd = node_.outputs_mut();
    if (cmd.motor_test.fresh) {
        cmd.motor_test.fresh = false;
        const bool stop = cmd.motor_test.timeout_s <= 0.0f;
        motor_test_ = stop ? 0 : cmd.motor_test.motor;
        motor_test_u_ = cmd.motor_test.throttle_pct;
        motor_test_end_us_ = now_us + static_cast<uint32_t>(cmd.motor_test.timeout_s * 1e6f);
        if (stop) node_.statustext(MAV_SEVERITY_INFO, "Motor test stopped");
    }
    if (motor_test_ != 0 && (cmd.armed || static_cast<int32_t>(now_us - motor_test_end_us_) >= 0)) {
        motor_test_ = 0;
        motor_test_u_ = 0.0f;
    }
}

}  // namespace ah::app
