// node_rx.cpp — the receive path of mav::Node: the generated parser per channel
// (signing checked by the library against our policy callback), re-scanning after a
// failed candidate frame, and dispatch by message id (what is not handled here goes
// to gcs_handle, gcs_*.cpp).
#include "mavlink/node.h"

#include <cmath>
#include <cstring>

#include "mavlink/frames.h"

namespace ah::mav {

void Node::poll_rx(Link &l, uint32_t now_us)
{
    uint8_t buf[128];
    // bounded work per pass: at most 4 chunks (512 bytes) per link; re-scans add at
    // most one frame length per failed candidate frame
    for (int chunk = 0; chunk < 4; ++chunk) {
        const size_t n = l.io->read(buf, sizeof buf);
        for (size_t k = 0; k < n; ++k) {
            rx_byte(l, buf[k], now_us);
            while (l.rescan_head < l.rescan_n) rx_byte(l, l.rescan[l.rescan_head++], now_us);
            l.rescan_head = l.rescan_n = 0;
        }
        if (n < sizeof buf) break;
    }
}

void Node::rx_byte(Link &l, uint8_t b, uint32_t now_us)
{
    mavlink_status_t &ps = m_mavlink_status[l.chan];
    const bool was_idle = ps.parse_state <= MAVLINK_PARSE_STATE_IDLE;
    mavlink_message_t msg;
    mavlink_status_t st;
    uint8_t r = mavlink_frame_char(l.chan, b, &msg, &st);
    if (was_idle) l.window_n = 0;
    if (!was_idle || ps.parse_state > MAVLINK_PARSE_STATE_IDLE || r != MAVLINK_FRAMING_INCOMPLETE) {
        if (l.window_n < sizeof l.window) l.window[l.window_n++] = b;
    }
    // the library lets a badly signed frame through when its id may come unsigned;
    // a frame that carries a signature must verify all the same
    if (r == MAVLINK_FRAMING_OK && l.signing_on && (msg.incompat_flags & MAVLINK_IFLAG_SIGNED) &&
        l.signing.last_status != MAVLINK_SIGNING_STATUS_OK) {
        r = MAVLINK_FRAMING_BAD_SIGNATURE;
    }
    if (r == MAVLINK_FRAMING_OK) {
        l.window_n = 0;
        ++l.c.rx_frames;
        if (rx_observer_ != nullptr) rx_observer_(rx_observer_ctx_, static_cast<int>(&l - links_), msg);
        handle(l, msg, now_us);
    } else if (r == MAVLINK_FRAMING_BAD_SIGNATURE) {
        ++l.c.rx_bad_signature;
        // a signed frame whose signature fails may be a truncated frame that took the
        // next frame's first bytes as its signature, or garbage whose CRC held by
        // chance: either way a real frame can start inside it, so it is parsed again
        // from the byte after its start. An unsigned frame refused on a signed link
        // passed its CRC and is whole: re-scanning it would only start false frames
        // at the 0xFD / 0xFE bytes of its own header and payload
        if (msg.incompat_flags & MAVLINK_IFLAG_SIGNED) requeue_window(l);
        l.window_n = 0;
    } else if (r == MAVLINK_FRAMING_BAD_CRC || (!was_idle && ps.parse_state <= MAVLINK_PARSE_STATE_IDLE)) {
        // the candidate failed (bad CRC or an impossible length): a real frame may
        // start inside it, so its bytes after the false start are parsed again,
        // ahead of what is still waiting in the re-scan buffer
        if (r == MAVLINK_FRAMING_BAD_CRC) ++l.c.rx_bad_crc;
        requeue_window(l);
        l.window_n = 0;
    }
}

void Node::requeue_window(Link &l)
{
    if (l.window_n <= 1) return;
    // window bytes came from the re-scan buffer or from later input, so the new
    // pending set (window after its first byte + what was still pending) never
    // exceeds one frame length
    uint8_t next[MAVLINK_MAX_PACKET_LEN];
    uint16_t n = 0;
    for (uint16_t k = 1; k < l.window_n && n < sizeof next; ++k) next[n++] = l.window[k];
    for (uint16_t k = l.rescan_head; k < l.rescan_n && n < sizeof next; ++k) next[n++] = l.rescan[k];
    std::memcpy(l.rescan, next, n);
    l.rescan_head = 0;
    l.rescan_n = n;
}

void Node::handle(Link &l, const mavlink_message_t &msg, uint32_t now_us)
{
    schedule_changed();  // a request may set a rate or ask for a stream now
    switch (msg.msgid) {
    case MAVLINK_MSG_ID_HEARTBEAT: {
        if (mavlink_msg_heartbeat_get_type(&msg) == MAV_TYPE_GCS) {
            gcs_seen_ = true;
            gcs_last_us_ = now_us;
        }
        break;
    }
    case MAVLINK_MSG_ID_TIMESYNC: {
        // MAVLink time synchronisation: a request (tc1 = 0) is answered with this clock in tc1 and
        // its ts1 echoed; the companion stamps VISION_POSITION_ESTIMATE on our clock with it
        mavlink_timesync_t t;
        mavlink_msg_timesync_decode(&msg, &t);
        if (t.tc1 == 0) {
            l.timesync_ts1 = t.ts1;
            l.timesync_pending = true;
            l.timesync_seen = true;
        }
        break;
    }
    case MAVLINK_MSG_ID_PARAM_REQUEST_LIST: {
        mavlink_param_request_list_t r;
        mavlink_msg_param_request_list_decode(&msg, &r);
        if (target_is_us(r.target_system)) l.param_list_next = 0;
        break;
    }
    case MAVLINK_MSG_ID_PARAM_REQUEST_READ: {
        mavlink_param_request_read_t r;
        mavlink_msg_param_request_read_decode(&msg, &r);
        if (!target_is_us(r.target_system)) break;
        const int idx = r.param_index >= 0 ? r.param_index : Params::find(r.param_id);
        if (idx >= 0 && idx < Params::count()) l.param_pending.set(idx);
        break;
    }
    case MAVLINK_MSG_ID_SERIAL_CONTROL: {
        // pass-through to the servo bus, from a USB ground tool only (never the radio)
        mavlink_serial_control_t r;
        mavlink_msg_serial_control_decode(&msg, &r);
        if (r.flags & SERIAL_CONTROL_FLAG_REPLY) break;
        if (l.kind != LinkKind::Usb || r.device != kServoSerialDevice || r.count > sizeof r.data) {
            ++l.c.rx_refused;
            break;
        }
        SerialControlRequest &q = out_.serial;
        q.fresh = true;
        q.link = static_cast<int8_t>(&l - links_);
        q.flags = r.flags;
        q.timeout_ms = r.timeout;
        q.baudrate = r.baudrate;
        q.count = r.count;
        std::memcpy(q.data, r.data, r.count);
        break;
    }
    case MAVLINK_MSG_ID_PARAM_SET:
        handle_param_set(l, msg);
        break;
    case MAVLINK_MSG_ID_COMMAND_LONG:
        handle_command(l, msg, now_us);
        break;
    case MAVLINK_MSG_ID_COMMAND_INT:
        handle_command_int(l, msg, now_us);
        break;
    case MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED: {
        mavlink_set_position_target_local_ned_t s;
        mavlink_msg_set_position_target_local_ned_decode(&msg, &s);
        if (!target_is_us(s.target_system) || s.coordinate_frame != MAV_FRAME_LOCAL_NED) {
            ++l.c.rx_refused;
            break;
        }
        const float p[3] = {s.x, s.y, s.z}, v[3] = {s.vx, s.vy, s.vz};
        PositionSetpoint sp;
        ned_to_enu(p, sp.pos);
        ned_to_enu(v, sp.vel);
        sp.yaw = yaw_ned_to_enu(s.yaw);
        sp.type_mask = s.type_mask;
        sp.time_us = now_us;
        bool finite = std::isfinite(sp.yaw) || (s.type_mask & POSITION_TARGET_TYPEMASK_YAW_IGNORE);
        for (int k = 0; k < 3; ++k) {
            if (!(s.type_mask & (POSITION_TARGET_TYPEMASK_X_IGNORE << k))) finite = finite && std::isfinite(sp.pos[k]);
            if (!(s.type_mask & (POSITION_TARGET_TYPEMASK_VX_IGNORE << k))) finite = finite && std::isfinite(sp.vel[k]);
        }
        if (!finite) {
            ++l.c.rx_refused;
            break;
        }
        {
            TextBuf why;  // geofence and setpoint limits: refused with the reason
            const bool has_pos = (s.type_mask & 7u) != 7u, has_vel = (s.type_mask & 0x38u) != 0x38u;
            if (!fence_allows_setpoint(fence_config(), home_, sp.pos, has_pos, sp.vel, has_vel, why)) {
                ++l.c.rx_refused;
                queue_text(l, MAV_SEVERITY_WARNING, why.c_str());
                break;
            }
        }
        sp.valid = true;
        out_.setpoint = sp;
        break;
    }
    case MAVLINK_MSG_ID_VISION_POSITION_ESTIMATE: {
        mavlink_vision_position_estimate_t v;
        mavlink_msg_vision_position_estimate_decode(&msg, &v);
        const float p[3] = {v.x, v.y, v.z};
        if (!(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.roll) &&
              std::isfinite(v.pitch) && std::isfinite(v.yaw))) {
            ++l.c.rx_refused;
            break;
        }
        CameraPose c;
        ned_to_enu(p, c.pos);
        euler_ned_frd_to_quat_enu_flu(v.roll, v.pitch, v.yaw, c.q);
        // covariance: upper triangle of the 6x6 (x y z roll pitch yaw), row-major;
        // diagonal position terms at 0, 6, 11; NaN first element = unknown
        if (std::isfinite(v.covariance[0]) && std::isfinite(v.covariance[6]) && std::isfinite(v.covariance[11])) {
            c.pos_var[0] = v.covariance[6];
            c.pos_var[1] = v.covariance[0];
            c.pos_var[2] = v.covariance[11];
        }
        c.time_us = v.usec;
        c.stamps_promised = l.timesync_seen;
        c.reset_counter = v.reset_counter;
        c.fresh = true;
        cam_seen_ = true;  // the camera-loss failsafe watches the arrivals
        cam_last_us_ = now_us;
        out_.camera = c;
        break;
    }
    case MAVLINK_MSG_ID_LANDING_TARGET: {
        // the pallet from the companion's markers; only a position in the local frame is used
        mavlink_landing_target_t t;
        mavlink_msg_landing_target_decode(&msg, &t);
        if (!t.position_valid || t.frame != MAV_FRAME_LOCAL_NED) break;
        const float p[3] = {t.x, t.y, t.z};
        bool finite = true;
        for (int k = 0; k < 3; ++k) finite = finite && std::isfinite(p[k]);
        for (int k = 0; k < 4; ++k) finite = finite && std::isfinite(t.q[k]);
        const double qn = static_cast<double>(t.q[0]) * t.q[0] + static_cast<double>(t.q[1]) * t.q[1] +
                          static_cast<double>(t.q[2]) * t.q[2] + static_cast<double>(t.q[3]) * t.q[3];
        if (!finite || !(qn > 0.5 && qn < 1.5)) {
            ++l.c.rx_refused;
            break;
        }
        SeenPallet &sp = out_.seen_pallet;
        ned_to_enu(p, sp.pos);
        // heading of the pallet's x axis in NED from its quaternion (ZYX yaw), then ENU
        const double w = t.q[0], x = t.q[1], y = t.q[2], z = t.q[3];
        sp.yaw = yaw_ned_to_enu(std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)));
        sp.time_us = now_us;
        sp.valid = true;
        break;
    }
    case MAVLINK_MSG_ID_SETUP_SIGNING: {
        mavlink_setup_signing_t s;
        mavlink_msg_setup_signing_decode(&msg, &s);
        if (!target_is_us(s.target_system)) break;
        if (l.kind != LinkKind::Usb) {  // the key never travels over the air
            ++l.c.rx_refused;
            queue_text(l, MAV_SEVERITY_WARNING, "SETUP_SIGNING refused: USB only");
            break;
        }
        params_.set_key(s.secret_key, s.initial_timestamp);
        (void)params_.save(storage_);
        for (int k = 0; k < n_links_; ++k) configure_signing(links_[k]);
        statustext(MAV_SEVERITY_NOTICE, params_.has_key() ? "Signing key set" : "Signing key cleared");
        break;
    }
    case MAVLINK_MSG_ID_AH_JOINT_TARGET: {
        mavlink_ah_joint_target_t t;
        mavlink_msg_ah_joint_target_decode(&msg, &t);
        if (!target_is_us(t.target_system)) break;
        bool ok = true;
        for (int k = 0; k < 2; ++k) {
            ok = ok && std::isfinite(t.position[k]) && t.position[k] >= cfg_.joint_min[k] &&
                 t.position[k] <= cfg_.joint_max[k];
        }
        if (!ok) {
            ++l.c.rx_refused;
            break;
        }
        for (int k = 0; k < 2; ++k) out_.joint_target[k] = t.position[k];
        break;
    }
    case MAVLINK_MSG_ID_AH_PICK_PLACE_MISSION: {
        // stored as received; the application validates it (mission rules) and answers
        mavlink_ah_pick_place_mission_t m;
        mavlink_msg_ah_pick_place_mission_decode(&msg, &m);
        if (!target_is_us(m.target_system)) break;
        MissionUpload u;
#define AH_FROM_MSG_V3(f) for (int k = 0; k < 3; ++k) u.desc.f[k] = m.f[k];
#define AH_FROM_MSG_S(f) u.desc.f = m.f;
        AH_MISSION_UPLOAD_FIELDS(AH_FROM_MSG_V3, AH_FROM_MSG_S)
#undef AH_FROM_MSG_V3
#undef AH_FROM_MSG_S
        u.fresh = true;
        out_.mission = u;
        break;
    }
    case MAVLINK_MSG_ID_HIL_SENSOR:
        handle_hil_sensor(l, msg);
        break;
    case MAVLINK_MSG_ID_AH_HIL_JOINT_SENSOR: {
        if (l.kind != LinkKind::Usb || params_.i(AH_PARAM_HIL_ENABLE) != 1) {
            ++l.c.rx_refused;
            break;
        }
        mavlink_ah_hil_joint_sensor_t j;
        mavlink_msg_ah_hil_joint_sensor_decode(&msg, &j);
        for (int k = 0; k < 2; ++k) {
            out_.hil.joint_pos[k] = j.position[k];
            out_.hil.joint_vel[k] = j.velocity[k];
            out_.hil.joint_effort[k] = j.effort[k];
        }
        out_.hil.joints_fresh = true;
        break;
    }
    default:
        gcs_handle(l, msg, now_us);  // gcs_*.cpp: SET_MODE, MAVFTP, ...
        break;
    }
}

void Node::handle_hil_sensor(Link &l, const mavlink_message_t &msg)
{
    if (l.kind != LinkKind::Usb || params_.i(AH_PARAM_HIL_ENABLE) != 1) {
        ++l.c.rx_refused;
        return;
    }
    mavlink_hil_sensor_t h;
    mavlink_msg_hil_sensor_decode(&msg, &h);
    HilInput &hil = out_.hil;
    // HIL_SENSOR is in the FRD body frame (MAVLink common.xml, HIL_SENSOR); the stack works in FLU
    const float acc[3] = {h.xacc, h.yacc, h.zacc}, gyr[3] = {h.xgyro, h.ygyro, h.zgyro},
                mag[3] = {h.xmag, h.ymag, h.zmag};
    frd_to_flu(acc, hil.imu.accel);
    frd_to_flu(gyr, hil.imu.gyro);
    frd_to_flu(mag, hil.imu.mag);
    hil.imu.time_us = h.time_usec;
    hil.imu.temperature_c = h.temperature;
    hil.baro.pressure_hpa = h.abs_pressure;
    hil.baro.temperature_c = h.temperature;
    hil.fields_updated = h.fields_updated;
    hil.time_us = h.time_usec;
    hil.fresh = true;
}

}  // namespace ah::mav
