// gcs_identity.cpp — who this vehicle is, for ground stations on connect:
// AUTOPILOT_VERSION (common.xml message 148: capabilities, versions, ids) and
// PROTOCOL_VERSION (message 300), sent on MAV_CMD_REQUEST_MESSAGE or the legacy
// MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES (mavlink.io services/version.md).
#include <cstring>

#include "mavlink/node.h"

#ifndef AH_FW_GIT_HASH
#define AH_FW_GIT_HASH "00000000"  // the first 8 hex digits of the commit (a build may define it)
#endif

namespace ah::mav {
namespace {

// flight_sw_version: major, minor, patch, FIRMWARE_VERSION_TYPE (common.xml AUTOPILOT_VERSION)
constexpr uint32_t kVersion = (0u << 24) | (18u << 16) | (0u << 8) | FIRMWARE_VERSION_TYPE_DEV;
constexpr uint16_t kVendorId = 0x16C0;   // PJRC (Teensy USB vendor id)
constexpr uint16_t kProductId = 0x0483;  // Teensy USB serial
// What the node really does; parameter integers travel byte-wise in param_value
// (mavlink.io services/parameter.md "Parameter Encoding")
constexpr uint64_t kCapabilities = MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE | MAV_PROTOCOL_CAPABILITY_COMMAND_INT |
                                   MAV_PROTOCOL_CAPABILITY_MISSION_INT |
                                   MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED |
                                   MAV_PROTOCOL_CAPABILITY_MAVLINK2;

}  // namespace

bool Node::identity_tx(Link &l, bool limited)
{
    mavlink_message_t msg;
    if (l.g.autopilot_version) {
        if (!fits(l, MAVLINK_MSG_ID_AUTOPILOT_VERSION, limited)) return false;
        // flight_custom_version: the git hash as 8 ASCII characters, how QGroundControl
        // reads it for every firmware but PX4 (ArduPilot's convention)
        uint8_t flight_custom[8], none[8] = {};
        std::memcpy(flight_custom, AH_FW_GIT_HASH, 8);
        uint8_t uid2[18] = {};
        // the encoding this link's PARAM_VALUEs use (see param_wire)
        const uint64_t caps = l.g.c_cast ? (kCapabilities & ~static_cast<uint64_t>(MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE)) |
                                               MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                                         : kCapabilities;
        mavlink_msg_autopilot_version_pack_chan(sysid_, compid_, l.chan, &msg, caps, kVersion, 0, 0, 0,
                                                flight_custom, none, none, kVendorId, kProductId, cfg_.uid, uid2);
        if (!emit(l, msg)) return false;
        l.g.autopilot_version = false;
    }
    if (l.g.protocol_version) {
        if (!fits(l, MAVLINK_MSG_ID_PROTOCOL_VERSION, limited)) return false;
        // version 200 = MAVLink 2.0; the library's spec hash is not known here: zeros
        const uint8_t hash[8] = {};
        mavlink_msg_protocol_version_pack_chan(sysid_, compid_, l.chan, &msg, 200, 100, 200, hash, hash);
        if (!emit(l, msg)) return false;
        l.g.protocol_version = false;
    }
    return true;
}

}  // namespace ah::mav
