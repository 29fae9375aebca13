// flight_estimator_inputs.cpp — what reaches the estimator besides the IMU predict: camera frames
// fused at their exposure time (the history of ah_est_history.h), refused and counted when
// they cannot be (older than the horizon, stamped in the future, unstamped on a link that
// promised stamps), and the IMU change-over: the hub switched IMU, so the gyro and
// accelerometer biases are now another chip's. The estimate keeps its attitude, position
// and velocity and their covariances; only the bias states are re-opened.
#include <cmath>

#include "app/flight_app.h"
#include "mavlink/text.h"

namespace ah::app {
namespace {
// an IMU change puts an unknown chip's bias under the filter: its covariance opens to half
// the range the estimator allows (ah_est_params_t gyro_bias_max / accel_bias_max), the
// cross-covariances with every other state go (the new chip's bias owes nothing to them)
constexpr double kBiasOpenFrac = 0.5;
constexpr uint32_t kCamTellUs = 5000000;  // at most one "frames refused" STATUSTEXT per 5 s

void open_block(ah_est_t &e, int first, double var)
{
    for (int k = 0; k < 3; ++k) {
        const int s = first + k;
        for (int i = 0; i < AH_EST_N; ++i) e.P[s * AH_EST_N + i] = e.P[i * AH_EST_N + s] = 0.0;
        e.P[s * (AH_EST_N + 1)] = var;
    }
}
}  // namespace

void FlightApp::estimator_reset()
{
    ah_est_hist_init(&hist_, 0.002);
    imu_source_seen_ = 0;
    imu_told_[0] = imu_told_[1] = 0;
    for (bool &k : bias_known_) k = false;
    cam_told_ = cam_usable_ = false;
}

void FlightApp::imu_changeover(uint8_t source)
{
    if (source == imu_source_seen_ || source > 2) return;
    const uint8_t old = imu_source_seen_;
    imu_source_seen_ = source;
    if (old == 0 || source == 0) return;  // first IMU, or none left: nothing to carry over
    ++cnt_.imu_switches;
    for (int k = 0; k < 3; ++k) bias_of_[old][k] = est_.x[AH_EST_BG + k];
    bias_known_[old] = true;
    // the gyro bias this chip had when it last flew, else none known: the range opens
    const double gmax = est_p_.gyro_bias_max * kBiasOpenFrac, amax = est_p_.accel_bias_max * kBiasOpenFrac;
    for (int k = 0; k < 3; ++k) est_.x[AH_EST_BG + k] = bias_known_[source] ? bias_of_[source][k] : 0.0;
    open_block(est_, AH_EST_BG, bias_known_[source] ? est_p_.relock_bias_sigma * est_p_.relock_bias_sigma
                                                    : gmax * gmax);
    open_block(est_, AH_EST_BA, amax * amax);
    for (int k = 0; k < 3; ++k) est_.x[AH_EST_BA + k] = 0.0;
    est_.accel_same = 0;
    est_.accel_stuck = 0;
    node_.statustext(MAV_SEVERITY_WARNING, source == 2 ? "IMU: fallback (MPU6050) in use, bias re-learnt"
                                                       : "IMU: primary (LSM6DSOX) back, bias restored");
}

// Each IMU's own state, told once per change after it first answered: lost (its driver's
// health failed), stuck (its samples repeat bit for bit while the other lives), back.
void FlightApp::imu_states_report()
{
    const sensors::HubOutput &o = hub_.output();
    static const char *const kName[2] = {"IMU: primary (LSM6DSOX) ", "IMU: fallback (MPU6050) "};
    const bool healthy[2] = {hub_.lsm().healthy(), hub_.mpu().healthy()};
    const bool ok[2] = {o.lsm_ok && healthy[0], o.mpu_ok && healthy[1]};
    for (int k = 0; k < 2; ++k) {
        if (ok[k]) imu_seen_ |= static_cast<uint8_t>(1 << k);
        const uint8_t st = ok[k] ? 0 : (healthy[k] ? 2 : 1);
        if (!(imu_seen_ & (1 << k)) || st == imu_told_[k]) continue;
        imu_told_[k] = st;
        mav::TextBuf t;
        t.add(kName[k]).add(st == 0 ? "healthy again" : (st == 1 ? "lost" : "stuck (identical samples)"));
        node_.statustext(st == 0 ? MAV_SEVERITY_INFO : MAV_SEVERITY_CRITICAL, t.c_str());
    }
}

void FlightApp::camera_task(uint32_t now_us)
{
    mav::CommandOutputs &cmd = node_.outputs_mut();
    if (!cmd.camera.fresh) return;
    cmd.camera.fresh = false;
    const mav::CameraPose &c = cmd.camera;
    const char *refused = nullptr;
    int rc = AH_OK;
    double age = 0.0;
    if (c.time_us == 0 && c.stamps_promised) {
        // a companion that synchronised its clock and then sends no stamp has lost its own
        // clock: the exposure time is unknown, and a guess is what flipped vehicles
        ++cnt_.cam_unstamped;
        ++cnt_.est_invalid;
        refused = "Camera frames unstamped on a synchronised link: refused";
    } else {
        // the age of the frame at the filter's newest IMU sample: from the sender's stamp on
        // our clock (TIMESYNC on the Pi, the shared clock in the SITL); an unstamped frame
        // from a link that never synchronised is taken as exposed when it arrived
        const uint32_t stamp = c.time_us == 0 ? now_us : static_cast<uint32_t>(c.time_us);
        age = static_cast<int32_t>(last_predict_us_ - stamp) * 1e-6;
        const uint32_t early0 = hist_.early;
        rc = ah_est_update_body_pose_at(&est_, &est_p_, &hist_, c.pos, c.q, age);
        if (rc == AH_OK) {
            ++cnt_.camera_updates;
            if (age > cfg_.rates.imu_us * 1e-6) ++cnt_.cam_delayed;
        } else if (rc == AH_EST_LATE) {
            ++cnt_.cam_late;
            ++cnt_.est_invalid;
            refused = "Camera frames older than the fusion horizon: refused";
        } else if (hist_.early != early0) {
            ++cnt_.cam_early;
            refused = "Camera frames stamped in the future: refused";
        }
        if (rc != AH_EST_LATE) count(rc);
    }
    if (!refused) {
        cam_usable_ = true;
        cam_usable_us_ = now_us;
    }
    if (refused && (!cam_told_ || now_us - cam_told_us_ >= kCamTellUs)) {
        mav::TextBuf t;
        t.add(refused);
        if (rc == AH_EST_LATE) t.add(" (").add_num(age * 1000.0, 0).add(" ms)");
        node_.statustext(MAV_SEVERITY_WARNING, t.c_str());
        cam_told_ = true;
        cam_told_us_ = now_us;
    }
}

}  // namespace ah::app
