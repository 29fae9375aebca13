// gcs_mission.cpp — the standard mission protocol (mavlink.io services/mission.md):
// upload (MISSION_COUNT -> MISSION_REQUEST_INT -> MISSION_ITEM_INT ... -> MISSION_ACK),
// download (MISSION_REQUEST_LIST -> MISSION_COUNT -> MISSION_REQUEST_INT / MISSION_REQUEST
// -> MISSION_ITEM_INT / MISSION_ITEM -> the GCS's MISSION_ACK), MISSION_CLEAR_ALL,
// MISSION_SET_CURRENT, MISSION_CURRENT and MISSION_ITEM_REACHED; mission types
// MISSION, RALLY (up to MissionStore::kRallyCapacity MAV_CMD_NAV_RALLY_POINT items: RTL
// returns to the nearest of home and these, gcs_modes.cpp) and FENCE (up to
// MissionStore::kFenceCapacity polygon vertices and circles, gcs_fence.cpp: zones the
// geofence adds to the GF_ parameters' cylinder about home).
// A stored plan is converted into the pick-and-place description (mission_convert.cpp)
// and flown by the same mission engine as AH_PICK_PLACE_MISSION.
#include <cmath>

#include "mavlink/node.h"
#include "mavlink/text.h"
#include "hal/flashmem.h"

namespace ah::mav {
static_assert(MissionStore::kFenceCapacity <= MissionStore::kCapacity, "fence uploads are staged in staging[]");
static_assert(MissionStore::kCapacity <= 32, "GcsLinkState::mis_items holds one bit per item");
namespace {

constexpr uint32_t kRetryUs = 1500000;  // re-request an item after this long (mission.md: 1500 ms default)
constexpr uint8_t kRetries = 5;

bool is_nav(uint16_t cmd)
{
    return cmd == MAV_CMD_NAV_WAYPOINT || cmd == MAV_CMD_NAV_TAKEOFF || cmd == MAV_CMD_NAV_LAND;
}

bool supported(uint16_t cmd)
{
    return is_nav(cmd) || cmd == MAV_CMD_NAV_RETURN_TO_LAUNCH || cmd == MAV_CMD_DO_GRIPPER ||
           cmd == MAV_CMD_DO_CHANGE_SPEED;
}

bool frame_global(uint8_t f)
{
    return f == MAV_FRAME_GLOBAL || f == MAV_FRAME_GLOBAL_INT || f == MAV_FRAME_GLOBAL_RELATIVE_ALT ||
           f == MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;
}

bool frame_ok(uint8_t f)
{
    return frame_global(f) || f == MAV_FRAME_LOCAL_NED || f == MAV_FRAME_LOCAL_ENU || f == MAV_FRAME_MISSION;
}

AH_FLASHMEM int capacity(uint8_t type)
{
    return type == MAV_MISSION_TYPE_MISSION ? MissionStore::kCapacity
           : type == MAV_MISSION_TYPE_RALLY ? MissionStore::kRallyCapacity
           : type == MAV_MISSION_TYPE_FENCE ? MissionStore::kFenceCapacity
                                            : 0;
}

// The stored items of a mission type and their number.
AH_FLASHMEM const MissionItem *stored(const MissionStore &s, uint8_t type, uint16_t *n)
{
    *n = type == MAV_MISSION_TYPE_MISSION ? s.count
         : type == MAV_MISSION_TYPE_RALLY ? s.rally_count
         : type == MAV_MISSION_TYPE_FENCE ? s.fence_count
                                          : 0;
    return type == MAV_MISSION_TYPE_RALLY ? s.rally : type == MAV_MISSION_TYPE_FENCE ? s.fence : s.items;
}

AH_FLASHMEM void clear_fence(MissionStore &s)
{
    s.fence_count = 0;
    s.fence_zones = FenceZones();
}

}  // namespace

// One received item: the MAV_MISSION_RESULT it earns (ACCEPTED = keep going).
AH_FLASHMEM uint8_t Node::mission_check_item(const MissionItem &it, uint8_t type, bool float_x_nan, bool float_y_nan) const
{
    const bool rally = type == MAV_MISSION_TYPE_RALLY;
    if (rally ? it.command != MAV_CMD_NAV_RALLY_POINT : !supported(it.command)) return MAV_MISSION_UNSUPPORTED;
    if (!rally && !is_nav(it.command)) return MAV_MISSION_ACCEPTED;  // DO_ commands: no position
    if (!frame_ok(it.frame) || it.frame == MAV_FRAME_MISSION) return MAV_MISSION_UNSUPPORTED_FRAME;
    if (frame_global(it.frame) && !origin_.valid) return MAV_MISSION_UNSUPPORTED_FRAME;
    if (rally || it.command == MAV_CMD_NAV_WAYPOINT) {  // take-off and land may leave x / y open (here)
        if (float_x_nan) return MAV_MISSION_INVALID_PARAM5_X;
        if (float_y_nan) return MAV_MISSION_INVALID_PARAM6_Y;
    }
    if (!std::isfinite(it.z)) return MAV_MISSION_INVALID_PARAM7;
    return MAV_MISSION_ACCEPTED;
}

AH_FLASHMEM void Node::mission_reply_ack(Link &l, uint8_t result, uint8_t type, const mavlink_message_t &to)
{
    l.g.peer_sysid = to.sysid;
    l.g.peer_compid = to.compid;
    l.g.mis_ack = true;
    l.g.mis_ack_result = result;
    l.g.mis_type = type;
}

AH_FLASHMEM void Node::mission_item_in(Link &l, const mavlink_message_t &msg, const MissionItem &it, uint16_t seq, uint8_t type,
                           bool x_nan, bool y_nan)
{
    MissionTransfer &up = mstore_.up;
    if (!up.active || &links_[up.link] != &l || msg.sysid != up.sysid || type != up.type) {
        mission_reply_ack(l, MAV_MISSION_DENIED, type, msg);  // no upload from this partner in progress
        return;
    }
    if (seq != up.next) {
        if (seq + 1u == up.next) return;  // a duplicate of the previous item: already stored
        mission_reply_ack(l, MAV_MISSION_INVALID_SEQUENCE, type, msg);
        return;
    }
    const uint8_t r = type == MAV_MISSION_TYPE_FENCE ? fence_check_item(it, seq, up, origin_, x_nan, y_nan)
                                                     : mission_check_item(it, type, x_nan, y_nan);
    if (r != MAV_MISSION_ACCEPTED) {
        up.active = false;  // every refusal ends the transfer (mission.md)
        mission_reply_ack(l, r, type, msg);
        return;
    }
    mstore_.staging[seq] = it;
    up.next = static_cast<uint16_t>(seq + 1u);
    up.retries = 0;
    up.last_us = now_us_;
    if (up.next < up.count) {
        l.g.mis_request = up.next;
        return;
    }
    up.active = false;
    if (type == MAV_MISSION_TYPE_RALLY) {  // kept as sent; read when an RTL starts
        for (int k = 0; k < up.count; ++k) mstore_.rally[k] = mstore_.staging[k];
        mstore_.rally_count = up.count;
        mission_reply_ack(l, MAV_MISSION_ACCEPTED, type, msg);
        return;
    }
    if (type == MAV_MISSION_TYPE_FENCE) {  // judged by the geofence from the next pass on
        for (int k = 0; k < up.count; ++k) mstore_.fence[k] = mstore_.staging[k];
        mstore_.fence_count = up.count;
        fence_zones_from_items(mstore_.fence, up.count, origin_, &mstore_.fence_zones);
        mission_reply_ack(l, MAV_MISSION_ACCEPTED, type, msg);
        return;
    }
    MissionUpload u;
    const char *why = mission_to_pick_place(mstore_.staging, up.count, origin_, &u);
    if (why != nullptr) {
        TextBuf t;
        t.add("Mission refused: ").add(why);
        queue_text(l, MAV_SEVERITY_WARNING, t.c_str());
        mission_reply_ack(l, MAV_MISSION_INVALID, type, msg);
        return;
    }
    for (int k = 0; k < up.count; ++k) mstore_.items[k] = mstore_.staging[k];
    mstore_.count = up.count;
    mstore_.current = 0;
    mstore_.reached_sent = -1;
    ++mstore_.id;
    if (u.desc.speed_xy <= 0 && gcs_.speed_xy > 0) u.desc.speed_xy = gcs_.speed_xy;
    u.fresh = true;
    out_.mission = u;  // the application checks it against the mission rules and says so
    mission_reply_ack(l, MAV_MISSION_ACCEPTED, type, msg);
    for (int k = 0; k < n_links_; ++k) links_[k].g.mis_current = true;
}

AH_FLASHMEM bool Node::mission_handle(Link &l, const mavlink_message_t &msg)
{
    switch (msg.msgid) {
    case MAVLINK_MSG_ID_MISSION_COUNT: {
        mavlink_mission_count_t c;
        mavlink_msg_mission_count_decode(&msg, &c);
        if (!target_is_us(c.target_system)) return true;
        const bool plan = c.mission_type == MAV_MISSION_TYPE_MISSION;
        if (plan && in_->mission_active) {
            mission_reply_ack(l, MAV_MISSION_DENIED, c.mission_type, msg);  // never replace the plan being flown
            return true;
        }
        if (c.count > capacity(c.mission_type)) {
            mission_reply_ack(l, MAV_MISSION_NO_SPACE, c.mission_type, msg);
            return true;
        }
        if (c.count == 0) {
            if (plan) {
                mstore_.count = 0;
                ++mstore_.id;
            } else if (c.mission_type == MAV_MISSION_TYPE_RALLY) {
                mstore_.rally_count = 0;
            } else if (c.mission_type == MAV_MISSION_TYPE_FENCE) {
                clear_fence(mstore_);
            }
            mission_reply_ack(l, MAV_MISSION_ACCEPTED, c.mission_type, msg);
            return true;
        }
        MissionTransfer &up = mstore_.up;
        up = MissionTransfer();
        up.active = true;
        up.link = static_cast<int>(&l - links_);
        up.sysid = msg.sysid;
        up.compid = msg.compid;
        up.count = c.count;
        up.type = c.mission_type;
        up.last_us = now_us_;
        l.g.peer_sysid = msg.sysid;
        l.g.peer_compid = msg.compid;
        l.g.mis_type = c.mission_type;
        l.g.mis_request = 0;
        return true;
    }
    case MAVLINK_MSG_ID_MISSION_ITEM_INT: {
        mavlink_mission_item_int_t m;
        mavlink_msg_mission_item_int_decode(&msg, &m);
        if (!target_is_us(m.target_system)) return true;
        MissionItem it;
        it.param[0] = m.param1, it.param[1] = m.param2, it.param[2] = m.param3, it.param[3] = m.param4;
        it.x = m.x, it.y = m.y, it.z = m.z, it.command = m.command, it.frame = m.frame, it.autocontinue = m.autocontinue;
        mission_item_in(l, msg, it, m.seq, m.mission_type, false, false);
        return true;
    }
    case MAVLINK_MSG_ID_MISSION_ITEM: {  // the float form (deprecated, still sent by some GCSs)
        mavlink_mission_item_t m;
        mavlink_msg_mission_item_decode(&msg, &m);
        if (!target_is_us(m.target_system)) return true;
        MissionItem it;
        it.param[0] = m.param1, it.param[1] = m.param2, it.param[2] = m.param3, it.param[3] = m.param4;
        const double scale = frame_global(m.frame) ? 1e7 : 1e4;
        const bool xn = !std::isfinite(m.x), yn = !std::isfinite(m.y);
        it.x = xn ? 0 : static_cast<int32_t>(std::lround(m.x * scale));
        it.y = yn ? 0 : static_cast<int32_t>(std::lround(m.y * scale));
        it.z = m.z, it.command = m.command, it.frame = m.frame, it.autocontinue = m.autocontinue;
        mission_item_in(l, msg, it, m.seq, m.mission_type, xn, yn);
        return true;
    }
    case MAVLINK_MSG_ID_MISSION_REQUEST_LIST: {
        mavlink_mission_request_list_t r;
        mavlink_msg_mission_request_list_decode(&msg, &r);
        if (!target_is_us(r.target_system)) return true;
        l.g.peer_sysid = msg.sysid;
        l.g.peer_compid = msg.compid;
        l.g.mis_type = r.mission_type;
        l.g.mis_count = true;
        return true;
    }
    case MAVLINK_MSG_ID_MISSION_REQUEST_INT:
    case MAVLINK_MSG_ID_MISSION_REQUEST: {
        // both carry target_system, target_component, seq, mission_type
        mavlink_mission_request_int_t r;
        mavlink_msg_mission_request_int_decode(&msg, &r);
        if (!target_is_us(r.target_system)) return true;
        uint16_t n = 0;
        (void)stored(mstore_, r.mission_type, &n);
        if (r.seq >= n) {
            mission_reply_ack(l, MAV_MISSION_INVALID_SEQUENCE, r.mission_type, msg);
            return true;
        }
        l.g.peer_sysid = msg.sysid;
        l.g.peer_compid = msg.compid;
        l.g.mis_type = r.mission_type;
        l.g.mis_items |= 1u << r.seq;  // r.seq < kCapacity <= 32
        l.g.mis_item_int = msg.msgid == MAVLINK_MSG_ID_MISSION_REQUEST_INT;
        return true;
    }
    case MAVLINK_MSG_ID_MISSION_CLEAR_ALL: {
        mavlink_mission_clear_all_t c;
        mavlink_msg_mission_clear_all_decode(&msg, &c);
        if (!target_is_us(c.target_system)) return true;
        const bool mine = c.mission_type == MAV_MISSION_TYPE_MISSION || c.mission_type == MAV_MISSION_TYPE_ALL;
        if (mine && in_->mission_active) {
            mission_reply_ack(l, MAV_MISSION_DENIED, c.mission_type, msg);
            return true;
        }
        if (c.mission_type == MAV_MISSION_TYPE_RALLY || c.mission_type == MAV_MISSION_TYPE_ALL) mstore_.rally_count = 0;
        if (c.mission_type == MAV_MISSION_TYPE_FENCE || c.mission_type == MAV_MISSION_TYPE_ALL) clear_fence(mstore_);
        if (mine) {
            mstore_.count = 0;
            mstore_.current = 0;
            ++mstore_.id;
            for (int k = 0; k < n_links_; ++k) links_[k].g.mis_current = true;
        }
        mission_reply_ack(l, MAV_MISSION_ACCEPTED, c.mission_type, msg);
        return true;
    }
    case MAVLINK_MSG_ID_MISSION_SET_CURRENT: {
        mavlink_mission_set_current_t c;
        mavlink_msg_mission_set_current_decode(&msg, &c);
        if (!target_is_us(c.target_system)) return true;
        if (c.seq >= mstore_.count || in_->mission_active) {
            // the pick-and-place runs from its start only
            queue_text(l, MAV_SEVERITY_WARNING, "MISSION_SET_CURRENT refused");
        } else {
            mstore_.current = c.seq;
        }
        for (int k = 0; k < n_links_; ++k) links_[k].g.mis_current = true;  // the answer either way
        return true;
    }
    case MAVLINK_MSG_ID_MISSION_ACK:  // the GCS ends a download: nothing to do
        return true;
    default:
        return false;
    }
}

AH_FLASHMEM bool Node::mission_tx(Link &l, bool limited)
{
    mavlink_message_t msg;
    const uint8_t ts = l.g.peer_sysid, tc = l.g.peer_compid;
    if (l.g.mis_ack) {
        if (!fits(l, MAVLINK_MSG_ID_MISSION_ACK_LEN, limited)) return false;
        mavlink_msg_mission_ack_pack_chan(sysid_, compid_, l.chan, &msg, ts, tc, l.g.mis_ack_result, l.g.mis_type);
        if (!emit(l, msg)) return false;
        l.g.mis_ack = false;
    }
    if (l.g.mis_count) {
        if (!fits(l, MAVLINK_MSG_ID_MISSION_COUNT_LEN, limited)) return false;
        uint16_t n = 0;
        (void)stored(mstore_, l.g.mis_type, &n);
        mavlink_msg_mission_count_pack_chan(sysid_, compid_, l.chan, &msg, ts, tc, n, l.g.mis_type);
        if (!emit(l, msg)) return false;
        l.g.mis_count = false;
    }
    if (l.g.mis_request >= 0) {
        if (!fits(l, MAVLINK_MSG_ID_MISSION_REQUEST_INT_LEN, limited)) return false;
        mavlink_msg_mission_request_int_pack_chan(sysid_, compid_, l.chan, &msg, ts, tc,
                                                  static_cast<uint16_t>(l.g.mis_request), mstore_.up.type);
        if (!emit(l, msg)) return false;
        l.g.mis_request = -1;
        mstore_.up.last_us = now_us_;
    }
    while (l.g.mis_items != 0) {
        if (!fits(l, MAVLINK_MSG_ID_MISSION_ITEM_INT_LEN, limited)) return false;
        uint16_t s = 0;
        while (!(l.g.mis_items & (1u << s))) ++s;
        uint16_t n = 0;
        const MissionItem &it = stored(mstore_, l.g.mis_type, &n)[s];
        const uint8_t cur = l.g.mis_type == MAV_MISSION_TYPE_MISSION && s == mstore_.current ? 1 : 0;
        if (l.g.mis_item_int) {
            mavlink_msg_mission_item_int_pack_chan(sysid_, compid_, l.chan, &msg, ts, tc, s, it.frame, it.command, cur,
                                                   it.autocontinue, it.param[0], it.param[1], it.param[2], it.param[3],
                                                   it.x, it.y, it.z, l.g.mis_type);
        } else {
            const double scale = frame_global(it.frame) ? 1e-7 : 1e-4;
            mavlink_msg_mission_item_pack_chan(sysid_, compid_, l.chan, &msg, ts, tc, s, it.frame, it.command, cur,
                                               it.autocontinue, it.param[0], it.param[1], it.param[2], it.param[3],
                                               static_cast<float>(it.x * scale), static_cast<float>(it.y * scale), it.z,
                                               l.g.mis_type);
        }
        if (!emit(l, msg)) return false;
        l.g.mis_items &= ~(1u << s);
    }
    if (l.g.mis_reached >= 0) {
        if (!fits(l, MAVLINK_MSG_ID_MISSION_ITEM_REACHED_LEN, limited)) return false;
        mavlink_msg_mission_item_reached_pack_chan(sysid_, compid_, l.chan, &msg, static_cast<uint16_t>(l.g.mis_reached));
        if (!emit(l, msg)) return false;
        l.g.mis_reached = -1;
    }
    if (l.g.mis_current) {
        if (!fits(l, MAVLINK_MSG_ID_MISSION_CURRENT_LEN, limited)) return false;
        const uint8_t state = mstore_.count == 0 ? MISSION_STATE_NO_MISSION
                              : in_->mission_active ? MISSION_STATE_ACTIVE
                              : mstore_.current >= mstore_.count ? MISSION_STATE_COMPLETE
                                                                 : MISSION_STATE_NOT_STARTED;
        mavlink_msg_mission_current_pack_chan(sysid_, compid_, l.chan, &msg, mstore_.current, mstore_.count, state,
                                              out_.mode == AH_MODE_MISSION ? 1 : 2);
        if (!emit(l, msg)) return false;
        l.g.mis_current = false;
    }
    return true;
}

// Once per pass: upload retries, and the current item from the mission engine's phase.
void Node::mission_update()
{
    MissionTransfer &up = mstore_.up;
    if (up.active && now_us_ - up.last_us > kRetryUs) {
        Link &l = links_[up.link];
        if (++up.retries > kRetries) {
            up.active = false;
            l.g.peer_sysid = up.sysid;
            l.g.peer_compid = up.compid;
            l.g.mis_ack = true;
            l.g.mis_ack_result = MAV_MISSION_OPERATION_CANCELLED;
            l.g.mis_type = up.type;
        } else {
            l.g.mis_request = up.next;
            up.last_us = now_us_;
        }
    }
    if (now_us_ - gcs_.mission_current_us >= 1000000u) {
        gcs_.mission_current_us = now_us_;
        for (int k = 0; k < n_links_; ++k) links_[k].g.mis_current = true;
    }
    if (mstore_.count == 0) return;
    const int cur = mission_item_of_phase(mstore_.items, mstore_.count, mission_status_.phase);
    if (cur < 0 || cur == mstore_.current) return;
    if (cur > mstore_.current) {
        for (int k = 0; k < n_links_; ++k) links_[k].g.mis_reached = cur - 1;
    }
    mstore_.current = static_cast<uint16_t>(cur);
    for (int k = 0; k < n_links_; ++k) links_[k].g.mis_current = true;
}

}  // namespace ah::mav
