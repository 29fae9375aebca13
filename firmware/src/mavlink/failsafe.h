// failsafe.h — the failsafe decision as a pure state machine with injected time
// (after PX4's commander/failsafe split): inputs in, action + raised/cleared cause
// bits out; no clock, no I/O. Cause bits are AH_FAILSAFE (aerohook.xml).
//   GCS heartbeat silent >= hold_s -> HOLD; >= land_s -> LAND (only once a GCS was seen)
//   battery below batt_low_v -> LAND (latched until disarmed)
//   estimator diverged -> DISARM on the ground, LAND in the air (latched until disarmed)
#pragma once

#include <cstdint>

namespace ah::mav {

enum FailsafeCause : uint8_t {
    kFsGcsHold = 1,
    kFsGcsLand = 2,
    kFsBattery = 4,
    kFsEstimator = 8,
};

enum class FailsafeAction : uint8_t { None, Hold, Land, Disarm };

struct FailsafeConfig {
    uint32_t gcs_hold_us = 5000000;
    uint32_t gcs_land_us = 15000000;
    float batt_low_v = 0;          // 0: off
    double est_ratio_max = 5.0;    // innovation test ratio counted as divergence
};

struct FailsafeInputs {
    uint32_t now_us = 0;
    bool gcs_seen = false;         // a GCS heartbeat arrived at least once
    uint32_t gcs_last_us = 0;      // when the last one arrived
    bool armed = false;
    bool airborne = false;
    bool batt_valid = false;
    float batt_v = 0;
    bool est_diverged = false;
    double est_innovation_ratio = 0;
};

struct FailsafeState {
    uint8_t active = 0;            // FailsafeCause bits
};

struct FailsafeResult {
    FailsafeAction action = FailsafeAction::None;
    uint8_t raised = 0;            // causes that became active in this call
    uint8_t cleared = 0;           // causes that went away in this call
};

FailsafeResult failsafe_update(FailsafeState &state, const FailsafeConfig &cfg, const FailsafeInputs &in);

}  // namespace ah::mav
