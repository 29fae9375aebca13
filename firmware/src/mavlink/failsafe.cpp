// failsafe.cpp — see failsafe.h. Deterministic in its inputs: tests drive it with
// any time sequence, SITL and the Teensy with their clocks.
#include "mavlink/failsafe.h"

namespace ah::mav {

FailsafeResult failsafe_update(FailsafeState &state, const FailsafeConfig &cfg, const FailsafeInputs &in)
{
    uint8_t next = 0;
    if (in.gcs_seen) {
        const uint32_t silent = in.now_us - in.gcs_last_us;  // unsigned: survives the 71-min wrap
        if (silent >= cfg.gcs_hold_us) next |= kFsGcsHold;
        if (silent >= cfg.gcs_land_us) next |= kFsGcsLand;
    }
    // battery and estimator causes latch while armed (a sagging battery recovers
    // under lower load; the landing must go on) and clear when disarmed
    const uint8_t latched = in.armed ? (state.active & (kFsBattery | kFsEstimator)) : 0;
    next |= latched;
    if (cfg.batt_low_v > 0 && in.batt_valid && in.batt_v < cfg.batt_low_v) next |= kFsBattery;
    if (in.est_diverged || in.est_innovation_ratio > cfg.est_ratio_max) next |= kFsEstimator;

    FailsafeResult r;
    r.raised = static_cast<uint8_t>(next & ~state.active);
    r.cleared = static_cast<uint8_t>(state.active & ~next);
    state.active = next;
    if (!in.armed) return r;  // causes are reported, but there is nothing to act on
    if ((next & kFsEstimator) && !in.airborne) {
        r.action = FailsafeAction::Disarm;
    } else if (next & (kFsEstimator | kFsBattery | kFsGcsLand)) {
        r.action = FailsafeAction::Land;
    } else if (next & kFsGcsHold) {
        r.action = FailsafeAction::Hold;
    }
    return r;
}

}  // namespace ah::mav
