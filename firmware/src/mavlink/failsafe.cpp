// failsafe.cpp — see failsafe.h. Deterministic in its inputs: tests drive it with
// any time sequence, SITL and the Teensy with their clocks.
#include "mavlink/failsafe.h"

namespace ah::mav {

FailsafeResult failsafe_update(FailsafeState &state, const FailsafeConfig &cfg, const FailsafeInputs &in)
{
    uint16_t next = 0;
    if (in.gcs_seen) {
        const uint32_t silent = in.now_us - in.gcs_last_us;  // unsigned: survives the 71-min wrap
        if (silent >= cfg.gcs_hold_us) next |= kFsGcsHold;
        if (silent >= cfg.gcs_land_us) next |= kFsGcsLand;
    }
    bool cam_land = false;
    if (in.cam_seen) {
        const uint32_t silent = in.now_us - in.cam_last_us;
        if (silent >= cfg.cam_hold_us) next |= kFsCamera;
        cam_land = silent >= cfg.cam_land_us;
    }
    // battery, fence and the level causes latch while armed (a sagging battery recovers
    // under lower load, an IMU that answers again is not trusted mid-descent: the
    // landing must go on) and clear when disarmed
    constexpr uint16_t kLatching = kFsBattery | kFsGeofence | kFsLevelCauses;
    next |= in.armed ? static_cast<uint16_t>(state.active & kLatching) : 0;
    if (cfg.batt_low_v > 0 && in.batt_valid && in.batt_v < cfg.batt_low_v) next |= kFsBattery;
    if (in.est_diverged || in.est_innovation_ratio > cfg.est_ratio_max) next |= kFsEstimator;
    if (in.imu_lost) next |= kFsImuLost;
    if (in.imu_stuck) next |= kFsStuck;
    if (in.attitude_limit) next |= kFsAttitude;
    if (in.servo_lost) next |= kFsServo;
    if (in.fence_breach && in.armed) next |= kFsGeofence;

    FailsafeResult r;
    r.raised = static_cast<uint16_t>(next & ~state.active);
    r.cleared = static_cast<uint16_t>(state.active & ~next);
    if (r.raised & kFsGeofence) state.fence_since_us = in.now_us;
    state.active = next;
    r.arm_safe = (next & kFsServo) != 0;
    if (!in.armed) return r;  // causes are reported, but there is nothing to act on
    const bool fence_land = (next & kFsGeofence) && in.now_us - state.fence_since_us >= cfg.fence_hold_us;
    if ((next & kFsLevelCauses) && in.landed) {
        r.action = FailsafeAction::Disarm;
    } else if (next & kFsLevelCauses) {
        r.action = FailsafeAction::LevelDescent;
    } else if ((next & (kFsBattery | kFsGcsLand)) || cam_land || fence_land) {
        r.action = FailsafeAction::Land;
    } else if (next & (kFsGcsHold | kFsCamera | kFsGeofence)) {
        r.action = FailsafeAction::Hold;
    }
    return r;
}

const char *failsafe_cause_name(int bit)
{
    static const char *const kNames[kFsCauseCount] = {"GCS lost",    "GCS lost",       "battery low",
                                                      "estimator",   "IMU lost",       "IMU stuck",
                                                      "attitude limit", "camera lost", "servos lost",
                                                      "geofence"};
    return bit >= 0 && bit < kFsCauseCount ? kNames[bit] : "?";
}

const char *failsafe_action_name(FailsafeAction a)
{
    switch (a) {
    case FailsafeAction::Hold: return "HOLD";
    case FailsafeAction::Land: return "LAND";
    case FailsafeAction::Disarm: return "DISARM";
    case FailsafeAction::LevelDescent: return "LEVEL DESCENT";
    default: return "none";
    }
}

}  // namespace ah::mav
