// flight_mission_sense.cpp — FlightApp's side of what the mission senses beyond the
// estimate: the estimate's health (ok / degraded but flyable / lost), the measured
// vertical specific force and the arm's joint-2 torque for the load, the
// estimator-independent land detector, the hook's estimate (over the handle before the
// lift), and the pallet the camera sees (LANDING_TARGET) for re-planning the approach. See mission/mission.h and mission/load_detector.h.
#include <cmath>

#include "aerohook/ah_kinematics.h"
#include "app/flight_app.h"
#include "mavlink/failsafe.h"
#include "mavlink/text.h"

namespace ah::app {
namespace {
constexpr double kSeenPalletMaxOffset = 1.0;  // [m] farther from the plan is another object
constexpr double kSeenPalletMaxAgeUs = 500000;
}  // namespace

mission::Health FlightApp::mission_health(const double xi[AH_NQ], const double nu[AH_NV]) const
{
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(xi[i]) || !std::isfinite(nu[i])) return mission::Health::Lost;
    if (source_ != StateSource::Estimator) return mission::Health::Ok;
    if (node_.failsafe_active() & mav::kFsEstimator) return mission::Health::Lost;
    // degraded is flyable only while frames can close the covariance again: with the
    // camera lost the position only drifts, so the mission aborts at once (dead reckoning)
    if (node_.failsafe_active() & mav::kFsCamera) return mission::Health::Lost;
    // once aborting (latched in the mission) only the landing detection and the vertical
    // legs read the estimate, and they need the height alone: judge the vertical channel only then
    const mission::Phase ph = mission_.phase();
    const int n = ph == mission::Phase::AbortHold || ph == mission::Phase::AbortLand ? 1 : 3;
    double worst = 0.0;
    for (int i = 3 - n; i < 3; ++i) {
        const double sd = std::sqrt(est_.P[(AH_EST_POS + i) * AH_EST_N + AH_EST_POS + i]);
        if (!std::isfinite(sd)) return mission::Health::Lost;
        worst = sd > worst ? sd : worst;
    }
    if (worst < cfg_.mission_fault_pos_std) return mission::Health::Ok;
    // a re-opened covariance after a relock or a few gated frames is flyable: the
    // mission holds still until it closes again (Mission: degraded_max_s), it does not land
    return worst < cfg_.mission_lost_pos_std ? mission::Health::Degraded : mission::Health::Lost;
}

void FlightApp::mission_sense(const double xi[AH_NQ], const double nu[AH_NV], mission::Input &in)
{
    // vertical specific force in {W}: f_W = R(q) f_B, its z row (IMU at the base CoM)
    const sensors::HubOutput &o = hub_.output();
    const double w = xi[3], x = xi[4], y = xi[5], z = xi[6];
    const double *f = o.imu.accel;
    const double fz = 2.0 * (x * z - w * y) * f[0] + 2.0 * (y * z + w * x) * f[1] + (1.0 - 2.0 * (x * x + y * y)) * f[2];
    const bool imu_ok = !monitor_.state().imu_lost && !monitor_.state().imu_stuck;
    in.f_wz = imu_ok && std::isfinite(fz) ? fz : NAN;
    // joint 2's torque and its lever on a vertical pull at the hook (virtual work:
    // tau_2 = F dz_hook/dtheta_2), by a difference of the forward kinematics; two
    // kinematics a control step, so only while the mission reads it (after its baseline)
    const dxl::JointState &j2 = chain_.joint(1);
    in.tau_j2 = j2.healthy ? j2.torque_nm : NAN;
    in.lever_j2 = 0.0;
    if (j2.healthy && std::fabs(xi[8]) > 0.05 && mission_.reads_arm_lever()) {
        const double d = 0.01;
        double a[AH_NQ] = {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, xi[7], xi[8] - d};
        double b[AH_NQ] = {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, xi[7], xi[8] + d};
        ah_kin_t ka, kb;
        if (ah_kinematics(&vehicle_, a, &ka) == AH_OK && ah_kinematics(&vehicle_, b, &kb) == AH_OK)
            in.lever_j2 = (kb.hook_W[2] - ka.hook_W[2]) / (2.0 * d);
    }
    in.ground_contact = land_det_.landed() ? 1 : 0;
    // the hook where the estimate puts it, for the phases that bring it to the loop
    const mission::Phase ph = mission_.phase();
    if (ph == mission::Phase::LowerHook || ph == mission::Phase::Lift) {
        ah_kin_t k;
        double J[48];
        if (ah_kinematics(&vehicle_, xi, &k) == AH_OK && ah_hook_jacobian_nu(&vehicle_, xi, J) == AH_OK) {
            for (int i = 0; i < 3; ++i) {
                in.hook[i] = k.hook_W[i];
                double v = 0.0;
                for (int j = 0; j < AH_NV; ++j) v += J[i * AH_NV + j] * nu[j];
                in.hook_vel[i] = v;
            }
        }
    }
}

void FlightApp::mission_observe(uint32_t now_us, const mission::Input &in)
{
    const mav::SeenPallet &sp = node_.outputs().seen_pallet;
    if (!sp.valid || sp.time_us == seen_pallet_used_us_) return;
    seen_pallet_used_us_ = sp.time_us;
    if (static_cast<uint32_t>(now_us - sp.time_us) > kSeenPalletMaxAgeUs) return;
    const double dx = sp.pos[0] - mission_desc_.pallet[0], dy = sp.pos[1] - mission_desc_.pallet[1];
    if (dx * dx + dy * dy > kSeenPalletMaxOffset * kSeenPalletMaxOffset) return;
    const mission::Phase before = mission_.phase();
    if (mission_.observe_pallet(sp.pos, sp.yaw, in) && !seen_pallet_said_) {
        seen_pallet_said_ = true;
        mav::TextBuf t;
        t.add("Mission pallet: seen ").add_num(std::sqrt(dx * dx + dy * dy) * 100.0, 0).add(" cm off, ");
        t.add(mission::phase_name(before));  // STATUSTEXT holds 50 characters
        node_.statustext(MAV_SEVERITY_INFO, t.c_str());
    }
}

}  // namespace ah::app
