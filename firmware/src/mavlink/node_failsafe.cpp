// node_failsafe.cpp — the node's side of the failsafes: the pure machine
// (failsafe.h) fed from the parameters, the vehicle inputs and the links once per
// update, its action applied to the mode, and the STATUSTEXT of each transition:
// "Failsafe: IMU lost, LEVEL DESCENT" when a cause rises (with the action then in
// force), "Failsafe cleared: camera lost" when one goes away. SYS_STATUS errors_count1
// and the HEARTBEAT (MAV_STATE_CRITICAL / EMERGENCY, custom mode) carry the state
// between transitions.
#include "mavlink/node.h"
#include "mavlink/text.h"

namespace ah::mav {
namespace {
constexpr uint8_t kModeHold = AH_MODE_HOLD, kModeLand = AH_MODE_LAND;
constexpr uint32_t kLandDisarmDelayUs = 2000000;  // on the ground in LAND this long -> disarm
}  // namespace

FenceConfig Node::fence_config() const
{
    FenceConfig f;
    f.max_dist = params_.f(AH_PARAM_GF_MAX_DIST);
    f.max_alt = params_.f(AH_PARAM_GF_MAX_ALT);
    f.max_speed = params_.f(AH_PARAM_GF_MAX_SPEED);
    f.zones = &mstore_.fence_zones;
    return f;
}

void Node::run_failsafe(uint32_t now_us)
{
    const VehicleInputs &in = *in_;
    if (fs_cfg_gen_ != params_gen_) {  // the parameters changed (or were never read): read them again
        const auto us = [](float s) { return static_cast<uint32_t>(s * 1e6f); };
        FailsafeConfig &cfg = fs_cfg_;
        cfg = FailsafeConfig();
        cfg.gcs_hold_us = us(params_.f(AH_PARAM_FS_GCS_HOLD_S));
        cfg.gcs_land_us = us(params_.f(AH_PARAM_FS_GCS_LAND_S));
        if (cfg.gcs_land_us < cfg.gcs_hold_us) cfg.gcs_land_us = cfg.gcs_hold_us;
        cfg.batt_low_v = params_.f(AH_PARAM_FS_BATT_LOW_V);
        cfg.est_ratio_max = params_.f(AH_PARAM_FS_EST_RATIO);
        cfg.cam_hold_us = us(params_.f(AH_PARAM_FS_CAM_HOLD_S));
        cfg.cam_land_us = us(params_.f(AH_PARAM_FS_CAM_LAND_S));
        if (cfg.cam_land_us < cfg.cam_hold_us) cfg.cam_land_us = cfg.cam_hold_us;
        cfg.fence_hold_us = us(params_.f(AH_PARAM_GF_HOLD_S));
        fence_cfg_ = fence_config();
        fs_cfg_gen_ = params_gen_;
    }
    const FailsafeConfig &cfg = fs_cfg_;
    FailsafeInputs fi;
    fi.now_us = now_us;
    fi.gcs_seen = gcs_seen_;
    fi.gcs_last_us = gcs_last_us_;
    fi.armed = out_.armed;
    fi.airborne = in.airborne;
    fi.landed = in.safety.landed;
    fi.batt_valid = in.battery.valid;
    fi.batt_v = in.battery.voltage_v;
    fi.est_diverged = in.estimator.diverged;
    fi.est_innovation_ratio = in.estimator.sustained_ratio;
    fi.imu_lost = in.safety.imu_lost;
    fi.imu_stuck = in.safety.imu_stuck;
    fi.attitude_limit = in.safety.attitude_limit;
    fi.cam_seen = cam_seen_;
    fi.cam_last_us = in.safety.cam_usable_valid ? in.safety.cam_usable_us : cam_last_us_;
    fi.servo_lost = in.safety.servo_lost;
    fi.fence_breach = out_.armed && fence_breached(fence_cfg_, home_, in.estimator.pos);
    const FailsafeResult r = failsafe_update(fs_, cfg, fi);
    report_failsafe(r);
    out_.arm_safe = r.arm_safe;
    out_.fs_action = static_cast<uint8_t>(r.action);
    if (r.action != FailsafeAction::LevelDescent && r.action != FailsafeAction::Disarm) out_.level_descent = false;
    switch (r.action) {
    case FailsafeAction::Disarm:
        set_armed(false, "failsafe on the ground");
        break;
    case FailsafeAction::LevelDescent:
        fs_land_latched_ = true;
        out_.level_descent = true;
        out_.mode = kModeLand;
        break;
    case FailsafeAction::Land:
        fs_land_latched_ = true;
        out_.mode = kModeLand;
        break;
    case FailsafeAction::Hold:
        if (!fs_land_latched_) out_.mode = kModeHold;
        break;
    case FailsafeAction::None:
        if (!fs_land_latched_) out_.mode = out_.pilot_mode;  // a HOLD ends when the GCS is back
        break;
    }
    // landing finished: on the ground in LAND for a while -> disarm; on the ground by
    // the estimator's height and by the independent land detector both (a failed
    // estimator must not disarm the vehicle in the air); the levelled descent is
    // disarmed by the application's detector alone
    if (out_.armed && out_.mode == kModeLand && !in.airborne && in.safety.landed && !out_.level_descent) {
        // (a separate flag, not "since == 0": the old "now | 1" stamp was 1 us in the future
        // on even times and the unsigned difference wrapped: LAND disarmed at once, in the air)
        if (!land_on_ground_) {
            land_on_ground_ = true;
            land_ground_since_us_ = now_us;
        }
        if (now_us - land_ground_since_us_ >= kLandDisarmDelayUs) set_armed(false, "landed");
    } else {
        land_on_ground_ = false;
    }
}


void Node::report_failsafe(const FailsafeResult &r)
{
    if ((r.raised | r.cleared) == 0) return;  // no transition: the usual pass
    for (int b = 0; b < kFsCauseCount; ++b) {
        const uint16_t bit = static_cast<uint16_t>(1u << b);
        if (r.raised & bit) {
            TextBuf t;
            t.add("Failsafe: ").add(failsafe_cause_name(b)).add(", ");
            t.add(bit == kFsServo ? "arm safe, mission abort" : failsafe_action_name(r.action));
            statustext(MAV_SEVERITY_CRITICAL, t.c_str());
        }
        if ((r.cleared & bit) && bit != kFsGcsLand) {  // GCS regained is said once, with the HOLD bit
            TextBuf t;
            t.add("Failsafe cleared: ").add(bit == kFsGcsHold ? "GCS regained" : failsafe_cause_name(b));
            statustext(MAV_SEVERITY_INFO, t.c_str());
        }
    }
}

}  // namespace ah::mav
