// gcs_modes.cpp — flight modes a ground station knows by name: the standard modes
// service (mavlink.io services/standard_modes.md: AVAILABLE_MODES, CURRENT_MODE,
// AVAILABLE_MODES_MONITOR, MAV_CMD_DO_SET_STANDARD_MODE), the SET_MODE message, and
// the mode-changing commands NAV_TAKEOFF, NAV_LAND, NAV_RETURN_TO_LAUNCH (common.xml
// MAV_CMD). The node flies take-off and RTL itself by handing the controller position
// setpoints, the same path as SET_POSITION_TARGET_LOCAL_NED; RTL returns to the
// nearest of home and the uploaded rally points.
//
// custom_mode on the wire (HEARTBEAT, CURRENT_MODE, AVAILABLE_MODES): clients decode it
// from HEARTBEAT.autopilot, and this vehicle says MAV_AUTOPILOT_GENERIC. MAVSDK then
// reads PX4's layout (px4_custom_mode.h: main mode in bits 16-23, sub mode in bits
// 24-31); pymavlink and MAVProxy read ArduCopter's numbers (mavutil.mode_mapping_acm,
// chosen by MAV_TYPE_QUADROTOR). One number cannot be both, so each link carries one
// numbering (GCS_MODE_MAP): PX4's, until the client on that link shows it follows
// ArduPilot's conventions (REQUEST_DATA_STREAM, MAVFTP "@PARAM/" download, C-cast
// parameter values, an ArduCopter mode number), then ArduCopter's. Internally the mode
// is AH_MODE, numbered as ArduCopter. Mode commands are read in both numberings.
#include <cmath>
#include <cstring>

#include "mavlink/node.h"
#include "mavlink/text.h"
#include "hal/flashmem.h"

namespace ah::mav {
namespace {

// PX4 custom mode parts (PX4 commander px4_custom_mode.h, as MAVSDK and pymavlink copy it)
constexpr uint8_t kPx4Manual = 1, kPx4Auto = 4, kPx4Offboard = 6, kPx4Stabilized = 7;
constexpr uint8_t kPx4AutoLoiter = 3, kPx4AutoMission = 4, kPx4AutoRtl = 5, kPx4AutoLand = 6;

struct ModeInfo {
    uint8_t custom;    // AH_MODE (= the ArduCopter number)
    uint8_t px4_main, px4_sub;
    uint8_t standard;  // MAV_STANDARD_MODE
    const char *name;
};
// index + 1 = AVAILABLE_MODES.mode_index. PX4 names: STABILIZED, Hold (AUTO_LOITER),
// OFFBOARD, MISSION, RTL, LAND; ArduCopter names: STABILIZE, LOITER, GUIDED, AUTO, RTL, LAND.
// MISSION is entered by starting the uploaded mission (MAV_CMD_MISSION_START, or a mode
// change to it as PX4's Mission mode and ArduCopter's AUTO start theirs).
const ModeInfo kModes[] = {
    {AH_MODE_MANUAL, kPx4Stabilized, 0, MAV_STANDARD_MODE_NON_STANDARD, "MANUAL"},
    {AH_MODE_HOLD, kPx4Auto, kPx4AutoLoiter, MAV_STANDARD_MODE_POSITION_HOLD, "HOLD"},
    {AH_MODE_OFFBOARD, kPx4Offboard, 0, MAV_STANDARD_MODE_NON_STANDARD, "OFFBOARD"},
    {AH_MODE_MISSION, kPx4Auto, kPx4AutoMission, MAV_STANDARD_MODE_MISSION, "MISSION"},
    {AH_MODE_RTL, kPx4Auto, kPx4AutoRtl, MAV_STANDARD_MODE_SAFE_RECOVERY, "RTL"},
    {AH_MODE_LAND, kPx4Auto, kPx4AutoLand, MAV_STANDARD_MODE_LAND, "LAND"},
};
constexpr uint8_t kModeMapPerLink = 0, kModeMapPx4 = 1;  // GCS_MODE_MAP (2: ArduCopter everywhere)
constexpr uint8_t kFtpOpOpenFileRO = 4;                  // mavlink.io services/ftp.md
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

// PX4 (main, sub) -> AH_MODE, or -1. PX4's MANUAL is taken as our MANUAL too.
int by_px4(long main, long sub)
{
    if (main == kPx4Manual && sub == 0) return AH_MODE_MANUAL;
    for (const ModeInfo &m : kModes) {
        if (m.px4_main == main && m.px4_sub == sub) return m.custom;
    }
    return -1;
}

uint32_t px4_word(uint8_t main, uint8_t sub) { return static_cast<uint32_t>(main) << 16 | static_cast<uint32_t>(sub) << 24; }

double yaw_of(const double q[4])  // ENU yaw of the body x axis (q = w, x, y, z, body -> world)
{
    return std::atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
}

}  // namespace

bool ah_mode_valid(long custom_mode)
{
    return custom_mode >= 0 && custom_mode <= 255 && by_custom(static_cast<uint8_t>(custom_mode)) != nullptr;
}

AH_FLASHMEM uint8_t Node::mission_start(Link &l)
{
    if (!out_.armed) {
        queue_text(l, MAV_SEVERITY_WARNING, "Mission start refused: disarmed");
        return MAV_RESULT_DENIED;
    }
    if (!in_->estimator.converged || in_->estimator.diverged) {
        queue_text(l, MAV_SEVERITY_WARNING, "Mission start refused: estimator");
        return MAV_RESULT_TEMPORARILY_REJECTED;
    }
    if (in_->mission_active) {
        queue_text(l, MAV_SEVERITY_WARNING, "Mission start refused: running");
        return MAV_RESULT_DENIED;
    }
    if (!in_->mission_loaded) {
        queue_text(l, MAV_SEVERITY_WARNING, "Mission start refused: no mission");
        return MAV_RESULT_DENIED;
    }
    if (fs_.active != 0) {
        queue_text(l, MAV_SEVERITY_WARNING, "Mission start refused: failsafe");
        return MAV_RESULT_TEMPORARILY_REJECTED;
    }
    out_.mission_cmd = MissionCommand::Start;
    // shown as MISSION while it flies (modes_update); a LAND / RTL left over from the last
    // flight would hide it, and the mission's end falls back to HOLD, as PX4's does
    if (out_.pilot_mode == AH_MODE_LAND || out_.pilot_mode == AH_MODE_RTL) out_.pilot_mode = out_.mode = AH_MODE_HOLD;
    return MAV_RESULT_ACCEPTED;
}

bool Node::ardupilot_modes(const Link &l) const
{
    const int32_t map = params_.i(AH_PARAM_GCS_MODE_MAP);
    return map == kModeMapPerLink ? l.g.ardupilot_client : map != kModeMapPx4;
}

uint32_t Node::mode_wire(const Link &l, uint8_t mode) const
{
    if (ardupilot_modes(l)) return mode;
    const ModeInfo *m = by_custom(mode);
    return m ? px4_word(m->px4_main, m->px4_sub) : 0u;
}

// The client on this link follows ArduPilot's conventions: C-cast parameter values
// and (GCS_MODE_MAP = 0) ArduCopter's mode numbers from now on. restart_params: send
// the parameter list again, now as the client reads it.
AH_FLASHMEM void Node::ardupilot_client(Link &l, bool restart_params)
{
    if (l.g.ardupilot_client) return;
    l.g.ardupilot_client = true;
    l.g.c_cast = true;
    if (restart_params) l.param_list_next = 0;
}

// DO_SET_MODE param2 / param3 (pair = true) or SET_MODE.custom_mode -> AH_MODE, or -1.
// A value of 2^16 or more is PX4's whole custom_mode word (what QGroundControl sends
// back from AVAILABLE_MODES); below, PX4's (main, sub) pair of DO_SET_MODE on a
// PX4-numbered link, else the ArduCopter number. An ArduCopter number from a client on
// a PX4-numbered link (no PX4 mode of ours) tells that client's convention: the link
// switches.
AH_FLASHMEM int Node::mode_from_wire(Link &l, double custom, double sub, bool pair)
{
    if (!std::isfinite(custom) || custom < 0 || custom > 4294967295.0 || custom != std::floor(custom)) return -1;
    const uint32_t v = static_cast<uint32_t>(std::llround(custom));
    if (v >= 65536u) return by_px4((v >> 16) & 0xFFu, v >> 24);
    const long s = std::isfinite(sub) ? std::lround(sub) : 0;
    if (pair && !ardupilot_modes(l)) {
        const int m = by_px4(static_cast<long>(v), s);
        if (m >= 0) return m;
    }
    if (s != 0 || !ah_mode_valid(static_cast<long>(v))) return -1;
    if (params_.i(AH_PARAM_GCS_MODE_MAP) == kModeMapPerLink) ardupilot_client(l, true);
    return static_cast<int>(v);
}

// MAVFTP OpenFileRO of "@PARAM/...": ArduPilot's parameter download (MAVProxy's default).
AH_FLASHMEM void Node::modes_note_ftp(Link &l, const uint8_t payload[251])
{
    static const char kParamFile[] = "@PARAM/";
    if (payload[3] == kFtpOpOpenFileRO && std::memcmp(payload + 12, kParamFile, sizeof kParamFile - 1) == 0) {
        ardupilot_client(l, false);
    }
}

AH_FLASHMEM uint8_t Node::set_mode_checked(Link &l, uint8_t mode)
{
    if (!ah_mode_valid(mode)) return MAV_RESULT_DENIED;
    if (mode == AH_MODE_MISSION) return mission_start(l);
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
AH_FLASHMEM uint8_t Node::takeoff(Link &l, float alt)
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
        if (!fits(l, MAVLINK_MSG_ID_AVAILABLE_MODES_LEN, limited)) return false;
        int k = 0;
        while (!(l.g.modes_pending & (1u << k))) ++k;
        const ModeInfo &m = kModes[k];
        // the packer copies the field's whole 35 chars: from a zero-padded copy, never past the literal's end
        char name[sizeof(mavlink_available_modes_t::mode_name)] = {};
        for (size_t i = 0; i + 1 < sizeof name && m.name[i] != '\0'; ++i) name[i] = m.name[i];
        mavlink_msg_available_modes_pack_chan(sysid_, compid_, l.chan, &msg, kModeCount, static_cast<uint8_t>(k + 1),
                                              m.standard, mode_wire(l, m.custom), 0, name);
        if (!emit(l, msg)) return false;
        l.g.modes_pending &= static_cast<uint16_t>(~(1u << k));
    }
    if (l.g.current_mode) {
        if (!fits(l, MAVLINK_MSG_ID_CURRENT_MODE_LEN, limited)) return false;
        const ModeInfo *m = by_custom(out_.mode);
        mavlink_msg_current_mode_pack_chan(sysid_, compid_, l.chan, &msg, m ? m->standard : 0, mode_wire(l, out_.mode),
                                           mode_wire(l, out_.pilot_mode));
        if (!emit(l, msg)) return false;
        l.g.current_mode = false;
    }
    if (l.g.modes_monitor) {
        if (!fits(l, MAVLINK_MSG_ID_AVAILABLE_MODES_MONITOR_LEN, limited)) return false;
        // the set never changes, its numbering may: the sequence tells which (a client re-reads the modes)
        mavlink_msg_available_modes_monitor_pack_chan(sysid_, compid_, l.chan, &msg, ardupilot_modes(l) ? 1 : 0);
        if (!emit(l, msg)) return false;
        l.g.modes_monitor = false;
    }
    return true;
}

// REQUEST_MESSAGE for a standard-modes message: param2 = mode index (0 = all).
AH_FLASHMEM bool Node::gcs_request_modes(Link &l, uint32_t id, float param2)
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

AH_FLASHMEM uint8_t Node::mode_command(Link &l, const mavlink_command_long_t &c, bool *handled)
{
    *handled = true;
    switch (c.command) {
    case MAV_CMD_DO_SET_STANDARD_MODE: {
        const long want = std::isfinite(c.param1) ? std::lround(c.param1) : -1;
        for (const ModeInfo &m : kModes) {
            if (want > 0 && m.standard == want) return set_mode_checked(l, m.custom);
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

// The RTL's return point: the nearest (horizontally, from pos) of home and the rally
// points, as PX4's RTL_TYPE 0 and ArduPilot's rally points choose. A rally point's
// altitude is not used: the transit height is the RTL's, the landing is on the ground.
AH_FLASHMEM void Node::rtl_choose_point(const double pos[3])
{
    gcs_.rtl_xy[0] = gcs_.home[0];
    gcs_.rtl_xy[1] = gcs_.home[1];
    double best = std::hypot(pos[0] - gcs_.home[0], pos[1] - gcs_.home[1]);
    for (int k = 0; k < mstore_.rally_count; ++k) {
        const MissionItem &r = mstore_.rally[k];
        double enu[3];
        if (!frame_to_enu(origin_, r.frame, r.x, r.y, r.z, enu)) continue;  // a global point without an origin now
        const double d = std::hypot(pos[0] - enu[0], pos[1] - enu[1]);
        if (d < best) {
            best = d;
            gcs_.rtl_xy[0] = enu[0];
            gcs_.rtl_xy[1] = enu[1];
        }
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
    for (int k = 0; k < n_links_; ++k) {  // a link's numbering changed: say so at once
        Link &l = links_[k];
        const bool ap = ardupilot_modes(l);
        if (ap == l.g.modes_ardupilot) continue;
        l.g.modes_ardupilot = ap;
        l.g.current_mode = l.g.modes_monitor = true;
        l.next_due_us[kHeartbeat] = now_us_;
        l.wake_known = false;
    }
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
            rtl_choose_point(p);
        }
    }
    if (out_.mode != AH_MODE_RTL || !out_.armed || gcs_.rtl_descend_sent) return;
    const double *p = in.estimator.pos;
    if (gcs_.rtl_leg == 0 && std::fabs(p[2] - gcs_.rtl_z) < 0.15) {  // climbed: fly above the return point
        const double over[3] = {gcs_.rtl_xy[0], gcs_.rtl_xy[1], gcs_.rtl_z};
        command_setpoint(over);
        gcs_.rtl_leg = 1;
    } else if (gcs_.rtl_leg == 1 && std::hypot(p[0] - gcs_.rtl_xy[0], p[1] - gcs_.rtl_xy[1]) < kRtlArriveM) {
        gcs_.rtl_descend_sent = true;
        out_.pilot_mode = out_.mode = AH_MODE_LAND;  // the landing disarms on touchdown
        statustext(MAV_SEVERITY_INFO, gcs_.rtl_xy[0] == gcs_.home[0] && gcs_.rtl_xy[1] == gcs_.home[1]
                                          ? "RTL: above home, landing"
                                          : "RTL: above rally point, landing");
    }
}

}  // namespace ah::mav
