// node_internal.h — what the files of mav::Node (node*.cpp) share and nothing else
// includes: flight-mode ids, the message id of each telemetry stream, the signing
// policy callback.
#pragma once

#include <cstdint>

#include "mavlink/node.h"

namespace ah::mav {

inline constexpr uint8_t kModeManual = AH_MODE_MANUAL, kModeHold = AH_MODE_HOLD, kModeLand = AH_MODE_LAND,
                         kModeOffboard = AH_MODE_OFFBOARD;

inline constexpr uint32_t kStreamMsgId[kStreamCount] = {
    MAVLINK_MSG_ID_HEARTBEAT,        MAVLINK_MSG_ID_SYS_STATUS,          MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
    MAVLINK_MSG_ID_LOCAL_POSITION_NED, MAVLINK_MSG_ID_AH_ESTIMATOR_HEALTH, MAVLINK_MSG_ID_AH_JOINT_STATE,
    MAVLINK_MSG_ID_SERVO_OUTPUT_RAW, MAVLINK_MSG_ID_SCALED_PRESSURE,     MAVLINK_MSG_ID_HIGHRES_IMU,
};
inline constexpr uint32_t kStreamMsgLen[kStreamCount] = {  // their full payload lengths (Node::fits)
    MAVLINK_MSG_ID_HEARTBEAT_LEN,        MAVLINK_MSG_ID_SYS_STATUS_LEN,          MAVLINK_MSG_ID_ATTITUDE_QUATERNION_LEN,
    MAVLINK_MSG_ID_LOCAL_POSITION_NED_LEN, MAVLINK_MSG_ID_AH_ESTIMATOR_HEALTH_LEN, MAVLINK_MSG_ID_AH_JOINT_STATE_LEN,
    MAVLINK_MSG_ID_SERVO_OUTPUT_RAW_LEN, MAVLINK_MSG_ID_SCALED_PRESSURE_LEN,     MAVLINK_MSG_ID_HIGHRES_IMU_LEN,
};

// With signing enforced on a link, every frame must be signed (node_signing.cpp).
bool accept_unsigned(const mavlink_status_t *, uint32_t);

}  // namespace ah::mav
