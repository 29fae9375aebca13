// gcs_link.cpp — the node's ground-station services that are not a telemetry
// stream: the dispatch for messages node_rx.cpp does not handle (SET_MODE, MAVFTP),
// COMMAND_INT (answered with COMMAND_ACK like COMMAND_LONG, mavlink.io
// services/command.md), the commands and REQUEST_MESSAGE ids of the identity and
// standard-modes services, and their queued replies.
#include <cmath>
#include <cstring>

#include "mavlink/node.h"
#include "hal/flashmem.h"

namespace ah::mav {
namespace {

// MAVFTP (mavlink.io services/ftp.md): payload header offsets and codes used here
constexpr uint8_t kFtpOpNak = 129;
constexpr uint8_t kFtpErrUnknownCommand = 7;
constexpr float kSpeedMax = 5.0f;  // [m/s] DO_CHANGE_SPEED upper bound (the mission's transit speeds are < 1)

}  // namespace

// Parameter encoding per link (mavlink.io services/parameter.md "Parameter
// Encoding"): byte-wise, as AUTOPILOT_VERSION declares, until the client shows it
// reads values C-cast (ArduPilot's encoding, which MAVProxy and pymavlink's mavparm
// assume for every autopilot): a C-cast PARAM_SET for an integer parameter, or the
// ArduPilot-only REQUEST_DATA_STREAM. From then on that link gets C-cast values.
float Node::param_wire(const Link &l, int idx) const
{
    return l.g.c_cast ? params_.cast_value(idx) : params_.wire_value(idx);
}

AH_FLASHMEM void Node::param_client_encoding(Link &l, int idx, float wire, uint8_t wire_type)
{
    if (idx >= 0 && Params::def(idx).type != MAV_PARAM_TYPE_REAL32 && Params::looks_c_cast(wire, wire_type) &&
        !l.g.c_cast) {
        ardupilot_client(l, true);  // every value again, now as this client reads them
    }
}

void Node::gcs_handle(Link &l, const mavlink_message_t &msg, uint32_t)
{
    if (mission_handle(l, msg) || global_handle(l, msg)) return;
    switch (msg.msgid) {
    case MAVLINK_MSG_ID_REQUEST_DATA_STREAM:  // an ArduPilot-style client (see param_wire)
        ardupilot_client(l, true);
        break;
    case MAVLINK_MSG_ID_SET_MODE: {
        // common.xml SET_MODE (deprecated for MAV_CMD_DO_SET_MODE but sent by
        // pymavlink's set_mode and older GCSs): no reply message, HEARTBEAT shows it
        mavlink_set_mode_t s;
        mavlink_msg_set_mode_decode(&msg, &s);
        if (!target_is_us(s.target_system)) break;
        const int mode = (s.base_mode & MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) ? mode_from_wire(l, s.custom_mode, 0, false) : -1;
        if (mode < 0) {
            ++l.c.rx_refused;
            break;
        }
        (void)set_mode_checked(l, static_cast<uint8_t>(mode));
        break;
    }
    case MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL: {
        // no file system is offered: every request is NAKed at once, so a client
        // (MAVProxy's parameter download over FTP) falls back without a timeout
        mavlink_file_transfer_protocol_t f;
        mavlink_msg_file_transfer_protocol_decode(&msg, &f);
        if (!target_is_us(f.target_system)) break;
        l.g.ftp_seq = static_cast<uint16_t>(f.payload[0] | (f.payload[1] << 8));
        l.g.ftp_session = f.payload[2];
        l.g.ftp_opcode = f.payload[3];
        l.g.ftp_sysid = msg.sysid;
        l.g.ftp_compid = msg.compid;
        l.g.ftp_nak = f.payload[3] != kFtpOpNak && f.payload[3] != 128;  // never answer an ACK / NAK
        modes_note_ftp(l, f.payload);
        break;
    }
    default:
        break;
    }
}

AH_FLASHMEM void Node::handle_command_int(Link &l, const mavlink_message_t &msg, uint32_t now_us)
{
    mavlink_command_int_t ci;
    mavlink_msg_command_int_decode(&msg, &ci);
    if (!target_is_us(ci.target_system)) return;
    if (ci.command == MAV_CMD_DO_REPOSITION) {  // degE7 kept whole (a float holds ~0.3 m)
        const bool xy = ci.x != INT32_MAX && ci.y != INT32_MAX;  // INT32_MAX: keep (common.xml COMMAND_INT)
        queue_ack(l, ci.command, reposition(l, ci.x, ci.y, xy, ci.z, ci.frame), msg);
        return;
    }
    // the same handler as COMMAND_LONG; x / y scaled back to params 5 / 6 by frame
    // (common.xml COMMAND_INT: degE7 in global frames, m * 1e4 in local ones)
    double scale = 1.0;
    switch (ci.frame) {
    case MAV_FRAME_GLOBAL:
    case MAV_FRAME_GLOBAL_RELATIVE_ALT:
    case MAV_FRAME_GLOBAL_INT:
    case MAV_FRAME_GLOBAL_RELATIVE_ALT_INT:
    case MAV_FRAME_GLOBAL_TERRAIN_ALT:
    case MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: scale = 1e-7; break;
    case MAV_FRAME_LOCAL_NED:
    case MAV_FRAME_LOCAL_ENU:
    case MAV_FRAME_LOCAL_OFFSET_NED:
    case MAV_FRAME_BODY_NED:
    case MAV_FRAME_BODY_OFFSET_NED:
    case MAV_FRAME_BODY_FRD:
    case MAV_FRAME_LOCAL_FRD:
    case MAV_FRAME_LOCAL_FLU: scale = 1e-4; break;
    default: break;
    }
    mavlink_command_long_t cl{};
    cl.param1 = ci.param1;
    cl.param2 = ci.param2;
    cl.param3 = ci.param3;
    cl.param4 = ci.param4;
    cl.param5 = static_cast<float>(ci.x * scale);
    cl.param6 = static_cast<float>(ci.y * scale);
    cl.param7 = ci.z;
    cl.command = ci.command;
    cl.target_system = ci.target_system;
    cl.target_component = ci.target_component;
    // re-encoded with the sender's ids (the ACK goes back to them); packing counts a
    // transmit sequence number on the channel, which never left: restored
    mavlink_status_t *st = mavlink_get_channel_status(l.chan);
    const uint8_t seq = st->current_tx_seq;
    mavlink_message_t as_long;
    mavlink_msg_command_long_encode_chan(msg.sysid, msg.compid, l.chan, &as_long, &cl);
    st->current_tx_seq = seq;
    handle_command(l, as_long, now_us);
}

AH_FLASHMEM uint8_t Node::gcs_command(Link &l, const mavlink_command_long_t &c)
{
    switch (c.command) {
    case MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
        l.g.autopilot_version = true;
        return MAV_RESULT_ACCEPTED;
    case MAV_CMD_REQUEST_PROTOCOL_VERSION:
        l.g.protocol_version = true;
        return MAV_RESULT_ACCEPTED;
    case MAV_CMD_DO_CHANGE_SPEED: {
        // param1 speed type (0 airspeed, 1 ground speed; climb / descent not set
        // here), param2 speed [m/s], -1 = no change; at most GF_MAX_SPEED (when set).
        // The transit speed of the next mission, and of the one flying from now on
        // (its leg in progress included), as PX4 changes its cruise speed.
        const long type = std::lround(c.param1);
        if (c.param2 == -1.0f) return MAV_RESULT_ACCEPTED;
        const float gf = params_.f(AH_PARAM_GF_MAX_SPEED);
        const float max = gf > 0.0f && gf < kSpeedMax ? gf : kSpeedMax;
        if ((type != 0 && type != 1) || !(c.param2 > 0.0f && c.param2 <= max)) return MAV_RESULT_DENIED;
        gcs_.speed_xy = c.param2;
        if (in_->mission_active) out_.mission_speed_xy = c.param2;
        return MAV_RESULT_ACCEPTED;
    }
    default: {
        bool handled = false;
        uint8_t r = mode_command(l, c, &handled);
        if (!handled) r = global_command(l, c, &handled);
        return handled ? r : static_cast<uint8_t>(MAV_RESULT_UNSUPPORTED);
    }
    }
}

AH_FLASHMEM bool Node::gcs_request_message(Link &l, uint32_t id, float param2)
{
    switch (id) {
    case MAVLINK_MSG_ID_AUTOPILOT_VERSION: return l.g.autopilot_version = true;
    case MAVLINK_MSG_ID_PROTOCOL_VERSION: return l.g.protocol_version = true;
    default: return gcs_request_modes(l, id, param2) || global_request(l, id);
    }
}

void Node::gcs_service_tx(Link &l, bool limited)
{
    if (!l.g.queued()) return;  // nothing to send (identity_tx and mission_tx run from flash on the Teensy)
    if (!identity_tx(l, limited) || !mission_tx(l, limited) || !modes_tx(l, limited) || !global_tx(l, limited)) return;
    if (l.g.ftp_nak && fits(l, MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL_LEN, limited)) {
        uint8_t p[251] = {};
        const uint16_t seq = static_cast<uint16_t>(l.g.ftp_seq + 1u);  // a reply carries the request's seq + 1
        p[0] = static_cast<uint8_t>(seq & 0xFF);
        p[1] = static_cast<uint8_t>(seq >> 8);
        p[2] = l.g.ftp_session;
        p[3] = kFtpOpNak;
        p[4] = 1;  // size: one error byte
        p[5] = l.g.ftp_opcode;
        p[12] = kFtpErrUnknownCommand;
        mavlink_message_t msg;
        mavlink_msg_file_transfer_protocol_pack_chan(sysid_, compid_, l.chan, &msg, 0, l.g.ftp_sysid, l.g.ftp_compid, p);
        if (emit(l, msg)) l.g.ftp_nak = false;
    }
}

void Node::gcs_update(uint32_t)
{
    if (gcs_.params_gen != params_gen_) global_load_origin();
    modes_update();
    mission_update();
}

}  // namespace ah::mav
