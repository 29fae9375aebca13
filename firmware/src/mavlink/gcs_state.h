// gcs_state.h — what the ground-station services (identity, standard modes, MAVFTP
// refusal, COMMAND_INT; gcs_*.cpp) remember per link and per vehicle. Plain data,
// members of Node and of its Link (no heap).
#pragma once

#include <cstdint>

namespace ah::mav {

struct GcsLinkState {
    bool c_cast = false;             // the client on this link uses C-cast parameter values
    bool ardupilot_client = false;   // ... and follows ArduPilot's conventions (gcs_modes.cpp)
    bool modes_ardupilot = false;    // custom_mode numbering last announced: ArduCopter's (else PX4's)
    bool autopilot_version = false;  // AUTOPILOT_VERSION queued (REQUEST_MESSAGE 148 / cmd 520)
    bool protocol_version = false;   // PROTOCOL_VERSION queued (REQUEST_MESSAGE 300)
    uint16_t modes_pending = 0;      // bit i: AVAILABLE_MODES of mode index i + 1 queued
    bool current_mode = false;       // CURRENT_MODE queued (on request and on every change)
    bool modes_monitor = false;      // AVAILABLE_MODES_MONITOR queued
    bool home = false;               // HOME_POSITION queued (on request and when home moves)
    bool ftp_nak = false;            // a MAVFTP request waits for its NAK
    uint16_t ftp_seq = 0;            // its sequence number
    uint8_t ftp_session = 0, ftp_opcode = 0, ftp_sysid = 0, ftp_compid = 0;
    // mission protocol replies (gcs_mission.cpp), addressed to peer_sysid / peer_compid
    uint8_t peer_sysid = 0, peer_compid = 0;
    bool mis_count = false;          // MISSION_COUNT of mis_type queued
    uint32_t mis_items = 0;          // bit s: MISSION_ITEM(_INT) of seq s queued (MAVProxy asks for several at once)
    bool mis_item_int = true;        // ... as MISSION_ITEM_INT (else the float MISSION_ITEM)
    bool mis_ack = false;            // MISSION_ACK queued
    uint8_t mis_ack_result = 0, mis_type = 0;
    int mis_request = -1;            // MISSION_REQUEST_INT of this seq queued
    bool mis_current = false;        // MISSION_CURRENT queued
    int mis_reached = -1;            // MISSION_ITEM_REACHED of this seq queued
    bool origin = false;             // GPS_GLOBAL_ORIGIN queued
    uint32_t tel_next_us[5] = {};    // ground-station telemetry (gcs_global.cpp kTel*), next due
    uint32_t tel_period_us[5] = {};  // ... SET_MESSAGE_INTERVAL of each (0: the default rate, UINT32_MAX: off)

    // Any reply above queued (what gcs_service_tx sends): a pass with none skips it.
    // A new queued flag belongs here as well.
    bool queued() const
    {
        return autopilot_version || protocol_version || modes_pending != 0 || current_mode || modes_monitor || home ||
               ftp_nak || mis_count || mis_items != 0 || mis_ack || mis_request >= 0 || mis_current ||
               mis_reached >= 0 || origin;
    }
};

// RTL and take-off legs the node flies itself by handing the controller setpoints
// (the same path as SET_POSITION_TARGET_LOCAL_NED).
struct GcsState {
    uint8_t last_mode = 0xFF;        // mode seen at the previous pass (CURRENT_MODE on change)
    bool home_set = false;
    bool armed_seen = false;         // armed at the previous pass (home is set at arming)
    double rtl_z = 0;                // RTL transit height, ENU [m]
    uint8_t rtl_leg = 0;             // 0 climb, 1 fly above the return point
    double rtl_xy[2] = {0, 0};       // ENU [m]: the return point (home or the nearest rally point)
    double home[3] = {0, 0, 0};      // ENU [m], where the vehicle armed
    bool rtl_descend_sent = false;   // RTL: LAND requested once above the return point
    float speed_xy = 0;              // DO_CHANGE_SPEED [m/s], 0 = default
    uint32_t params_gen = 0;         // parameter generation the origin was read at
    uint32_t mission_current_us = 0; // last periodic MISSION_CURRENT (1 Hz, as GCSs expect it streamed)
};

// AH_MODE values this firmware flies (DO_SET_MODE / SET_MODE refuse the rest).
bool ah_mode_valid(long custom_mode);

}  // namespace ah::mav
