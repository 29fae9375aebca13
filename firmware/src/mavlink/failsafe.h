// failsafe.h — the failsafe decision as a pure state machine with injected time
// (after PX4's commander/failsafe split): inputs in, action + raised/cleared cause
// bits out; no clock, no I/O. Cause bits are AH_FAILSAFE (aerohook.xml).
//   GCS heartbeat silent >= hold_s -> HOLD; >= land_s -> LAND (only once a GCS was seen)
//   battery below batt_low_v -> LAND (latched until disarmed)
//   camera poses silent >= cam_hold -> HOLD; >= cam_land -> LAND (once a pose was seen;
//     the estimator holds on IMU + barometer with growing covariance meanwhile)
//   outside the geofence -> HOLD, after fence_hold -> LAND (latched until disarmed)
//   estimator diverged, every IMU lost, IMU stuck, attitude-rate / tilt limit ->
//     DISARM when the land detector says landed, else LEVEL_DESCENT: the estimator's
//     attitude cannot be trusted, so the vehicle levels on what is left and descends
//     at a fixed throttle ramp (latched until disarmed)
//   servos silent -> arm_safe (no flight action: the application parks the arm and
//     aborts a mission)
// Actions by precedence: DISARM > LEVEL_DESCENT > LAND > HOLD > NONE.
#pragma once

#include <cstdint>

namespace ah::mav {

enum FailsafeCause : uint16_t {
    kFsGcsHold = 1,
    kFsGcsLand = 2,
    kFsBattery = 4,
    kFsEstimator = 8,
    kFsImuLost = 16,
    kFsStuck = 32,
    kFsAttitude = 64,
    kFsCamera = 128,
    kFsServo = 256,
    kFsGeofence = 512,
};
constexpr int kFsCauseCount = 10;
// causes whose remedy is the levelled open-loop descent
constexpr uint16_t kFsLevelCauses = kFsEstimator | kFsImuLost | kFsStuck | kFsAttitude;

enum class FailsafeAction : uint8_t { None, Hold, Land, Disarm, LevelDescent };

struct FailsafeConfig {
    uint32_t gcs_hold_us = 5000000;
    uint32_t gcs_land_us = 15000000;
    float batt_low_v = 0;          // 0: off
    double est_ratio_max = 5.0;    // innovation test ratio counted as divergence
    uint32_t cam_hold_us = 500000;
    uint32_t cam_land_us = 5000000;
    uint32_t fence_hold_us = 2000000;
};

struct FailsafeInputs {
    uint32_t now_us = 0;
    bool gcs_seen = false;         // a GCS heartbeat arrived at least once
    uint32_t gcs_last_us = 0;      // when the last one arrived
    bool armed = false;
    bool airborne = false;         // unused by the machine (kept for its callers)
    bool landed = true;            // the estimator-independent land detector
    bool batt_valid = false;
    float batt_v = 0;
    bool est_diverged = false;
    double est_innovation_ratio = 0;
    bool imu_lost = false;         // no IMU delivers samples
    bool imu_stuck = false;        // identical samples over the window
    bool attitude_limit = false;   // body rate or tilt beyond the limits
    bool cam_seen = false;         // a camera pose arrived at least once
    uint32_t cam_last_us = 0;
    bool servo_lost = false;
    bool fence_breach = false;
};

struct FailsafeState {
    uint16_t active = 0;           // FailsafeCause bits
    uint32_t fence_since_us = 0;   // when the fence breach was raised
};

struct FailsafeResult {
    FailsafeAction action = FailsafeAction::None;
    bool arm_safe = false;         // park the arm, abort a mission
    uint16_t raised = 0;           // causes that became active in this call
    uint16_t cleared = 0;          // causes that went away in this call
};

FailsafeResult failsafe_update(FailsafeState &state, const FailsafeConfig &cfg, const FailsafeInputs &in);

// Short names of the causes ("GCS lost", "IMU lost", ...) and actions, for STATUSTEXT.
const char *failsafe_cause_name(int bit);
const char *failsafe_action_name(FailsafeAction a);

}  // namespace ah::mav
