// gcs_modes.cpp — flight modes a ground station knows by name: the standard modes
// service (mavlink.io services/standard_modes.md: AVAILABLE_MODES, CURRENT_MODE,
// AVAILABLE_MODES_MONITOR, MAV_CMD_DO_SET_STANDARD_MODE), the SET_MODE message, and
// the mode-changing commands NAV_TAKEOFF, NAV_LAND, NAV_RETURN_TO_LAUNCH (common.xml
// MAV_CMD). The node flies take-off and RTL itself by handing the controller position
// setpoints, the same path as SET_POSITION_TARGET_LOCAL_NED.
#include <cmath>

#include "mavlink/node.h"
#include "mavlink/text.h"

namespace ah::mav {
namespace {

struct ModeInfo {
    uint8_t custom;    // AH_MODE
    uint8_t standard;  // MAV_STANDARD_MODE
    const char *name;
    bool selectable;   // MISSION is entered by MAV_CMD_MISSION_START, not by a mode change
};
// index + 1 = AVAILABLE_MODES.mode_index
const ModeInfo kModes[] = {
    {AH_MODE_MANUAL, MAV_STANDARD_MODE_NON_STANDARD, "MANUAL", true},
    {AH_MODE_HOLD, MAV_STANDARD_MODE_POSITION_HOLD, "HOLD", true},
    {AH_MODE_OFFBOARD, MAV_STANDARD_MODE_NON_STANDARD, "OFFBOARD", true},
    {AH_MODE_MISSION, MAV_STANDARD_MODE_MISSION, "MISSION", false},
    {AH_MODE_RTL, MAV_STANDARD_MODE_SAFE_RECOVERY, "RTL", true},
    {AH_MODE_LAND, MAV_STANDARD_MODE_LAND, "LAND", true},
};
constexpr int kModeCount = static_cast<int>(sizeof kModes / sizeof kModes[0]);
constexpr double kDefaultTakeoffAlt = 1.0;  // [m] above home when NAV_TAKEOFF gives none
constexpr double kRtlMinAlt = 1.0;          // [m] above home for the RTL transit
constexpr double kRtlArriveM = 0.15;        // [m] horizontal distance to home that starts the descent

const ModeInfo *by_custom(uint8_t custom)
{
    for (const ModeInfo &m : kModes) {
        if (m.custom == custom) return &m;
    }
    return nullptr;
}

double yaw_of(const double q[4])  // ENU yaw of the body x axis (q = w, x, y, z, body -> world)
{
    return std::atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
}

}  // namespace

bool ah_mode_valid(long custom_mode)
{
    if (custom_mode < 0 || custom_mode > 255) return false;
    const ModeInfo *m = by_custom(static_cast<uint8_t>(custom_mode));
    return m != nullptr && m->selectable;
}

uint8_t Node::set_mode_checked(Link &l, uint8_t mode)
{
    if (!ah_mode_valid(mode)) return MAV_RESULT_DENIED;
    if ((fs_.active & ~kFsGcsHold) != 0 && out_.armed) {
        queue_text(l, MAV_SEVERITY_WARNING, "Mode change refused: failsafe");
        return MAV_RESULT_TEMPORARILY_REJECTED;  // a landing failsafe is running
    }
    out_.pilot_mode = mode;
    fs_land_latched_ = false;
    if (!(fs_.active & kFsGcsHold) || !out_.armed) out_.mode = mode;
    gcs_.rtl_descend_sent = false;
    TextBuf t;
    t.add("Mode ").add(by_custom(mode)->name);
    queue_text(l, MAV_SEVERITY_INFO, t.c_str());
    return MAV_RESULT_ACCEPTED;
}

void Node::command_setpoint(const double enu[3])
{
    PositionSetpoint sp;
    for (int k = 0; k < 3; ++k) sp.pos[k] = enu[k];
    sp.yaw = yaw_of(in_->estimator.q);
    sp.type_mask = POSITION_TARGET_TYPEMASK_VX_IGNORE | POSITION_TARGET_TYPEMASK_VY_IGNORE |
                   POSITION_TARGET_TYPEMASK_VZ_IGNORE | POSITION_TARGET_TYPEMASK_AX_IGNORE |
                   POSITION_TARGET_TYPEMASK_AY_IGNORE | POSITION_TARGET_TYPEMASK_AZ_IGNORE;
    sp.time_us = now_us_ | 1u;  // never 0: a consumer tells new setpoints by their time
    sp.valid = true;
    out_.setpoint = sp;
}

// NAV_TAKEOFF param7: altitude [m] above home (the vehicle has no absolute altitude
// reference without an origin); NaN: kDefaultTakeoffAlt.
uint8_t Node::takeoff(Link &l, float alt)
{
    if (!out_.armed) {
        queue_text(l, MAV_SEVERITY_WARNING, "Takeoff refused: disarmed");
        return MAV_RESULT_DENIED;
    }
    const double h = std::isfinite(alt) ? alt : kDefaultTakeoffAlt;
    if (!(h > 0.2 && h < 50.0)) return MAV_RESULT_DENIED;
    const uint8_t r = set_mode_checked(l, AH_MODE_OFFBOARD);
    if (r != MAV_RESULT_ACCEPTED) return r;
    const double *p = in_->estimator.pos;
    const double target[3] = {p[0], p[1], gcs_.home[2] + h};
    command_setpoint(target);
    return MAV_RESULT_ACCEPTED;
}

bool Node::modes_tx(Link &l, bool limited)
{
    mavlink_message_t msg;
    while (l.g.modes_pending != 0) {
        if (!fits(l, MAVLINK_MSG_ID_AVAILABLE_MODES, limited)) return false;
        int k = 0;
        while (!(l.g.modes_pending & (1u << k))) ++k;
        const ModeInfo &m = kModes[k];
        mavlink_msg_available_modes_pack_chan(sysid_, compid_, l.chan, &msg, kModeCount, static_cast<uint8_t>(k + 1),
                                              m.standard, m.custom, m.selectable ? 0 : MAV_MODE_PROPERTY_NOT_USER_SELECTABLE,
                                              m.name);
        if (!emit(l, msg)) return false;
        l.g.modes_pending &= static_cast<uint16_t>(~(1u << k));
    }
    if (l.g.current_mode) {
        if (!fits(l, MAVLINK_MSG_ID_CURRENT_MODE, limited)) return false;
        const ModeInfo *m = by_custom(out_.mode);
        mavlink_msg_current_mode_pack_chan(sysid_, compid_, l.chan, &msg, m ? m->standard : 0, out_.mode,
                                           out_.pilot_mode);
        if (!emit(l, msg)) return false;
        l.g.current_mode = false;
    }
    if (l.g.modes_monitor) {
        if (!fits(l, MAVLINK_MSG_ID_AVAILABLE_MODES_MONITOR, limited)) return false;
        mavlink_msg_available_modes_monitor_pack_chan(sysid_, compid_, l.chan, &msg, 0);  // the set never changes
        if (!emit(l, msg)) return false;
        l.g.modes_monitor = false;
    }
    return true;
}

// REQUEST_MESSAGE for a standard-modes message: param2 = mode index (0 = all).
bool Node::gcs_request_modes(Link &l, uint32_t id, float param2)
{
    if (id == MAVLINK_MSG_ID_AVAILABLE_MODES) {
        const long idx = std::isfinite(param2) ? std::lround(param2) : 0;
        if (idx < 0 || idx > kModeCount) return false;
        l.g.modes_pending |= static_cast<uint16_t>(idx == 0 ? (1u << kModeCount) - 1u : 1u << (idx - 1));
        return true;
    }
    if (id == MAVLINK_MSG_ID_CURRENT_MODE) return l.g.current_mode = true;
    if (id == MAVLINK_MSG_ID_AVAILABLE_MODES_MONITOR) return l.g.modes_monitor = true;
    return false;
}

uint8_t Node::mode_command(Link &l, const mavlink_command_long_t &c, bool *handled)
{
    *handled = true;
    switch (c.command) {
    case MAV_CMD_DO_SET_STANDARD_MODE: {
        const long want = std::isfinite(c.param1) ? std::lround(c.param1) : -1;
        for (const ModeInfo &m : kModes) {
            if (want > 0 && m.standard == want && m.selectable) return set_mode_checked(l, m.custom);
        }
        return MAV_RESULT_DENIED;  // a standard mode this vehicle does not fly
    }
    case MAV_CMD_NAV_TAKEOFF:
        return takeoff(l, c.param7);
    case MAV_CMD_NAV_LAND:
        if (!out_.armed) return MAV_RESULT_DENIED;
        return set_mode_checked(l, AH_MODE_LAND);
    case MAV_CMD_NAV_RETURN_TO_LAUNCH:
        if (!out_.armed || !gcs_.home_set) return MAV_RESULT_DENIED;
        return set_mode_checked(l, AH_MODE_RTL);
    default:
        *handled = false;
        return MAV_RESULT_UNSUPPORTED;
    }
}

// Once per pass: home at arming, CURRENT_MODE on change, the RTL legs.
void Node::modes_update()
{
    const VehicleInputs &in = *in_;
    if (out_.armed && !gcs_.armed_seen) {
        for (int k = 0; k < 3; ++k) gcs_.home[k] = in.estimator.pos[k];
        gcs_.home_set = true;
        for (int k = 0; k < n_links_; ++k) links_[k].g.home = true;
    }
    gcs_.armed_seen = out_.armed;
    // a running mission shows as MISSION unless a LAND (pilot or failsafe) or a
    // failsafe HOLD overrides it; its aborts and landings stay the engine's
    if (in.mission_active && out_.mode == out_.pilot_mode && out_.mode != AH_MODE_LAND) out_.mode = AH_MODE_MISSION;
    if (out_.mode != gcs_.last_mode) {
        if (out_.mode == AH_MODE_RTL) gcs_.rtl_descend_sent = false;
        gcs_.last_mode = out_.mode;
        for (int k = 0; k < n_links_; ++k) links_[k].g.current_mode = true;
        if (out_.mode == AH_MODE_RTL && out_.armed) {
            const double *p = in.estimator.pos;
            const double z = p[2] > gcs_.home[2] + kRtlMinAlt ? p[2] : gcs_.home[2] + kRtlMinAlt;
            const double climb[3] = {p[0], p[1], z};
            command_setpoint(climb);
            gcs_.rtl_z = z;
            gcs_.rtl_leg = 0;
        }
    }
    if (out_.mode != AH_MODE_RTL || !out_.armed || gcs_.rtl_descend_sent) return;
    const double *p = in.estimator.pos;
    if (gcs_.rtl_leg == 0 && std::fabs(p[2] - gcs_.rtl_z) < 0.15) {  // climbed: fly above home
        const double over[3] = {gcs_.home[0], gcs_.home[1], gcs_.rtl_z};
        command_setpoint(over);
        gcs_.rtl_leg = 1;
    } else if (gcs_.rtl_leg == 1 && std::hypot(p[0] - gcs_.home[0], p[1] - gcs_.home[1]) < kRtlArriveM) {
        gcs_.rtl_descend_sent = true;
        out_.pilot_mode = out_.mode = AH_MODE_LAND;  // the landing disarms on touchdown
        statustext(MAV_SEVERITY_INFO, "RTL: above home, landing");
    }
}

}  // namespace ah::mav
