// mav_channels.cpp — storage for the MAVLink library's per-channel parser state and
// receive buffers (MAVLINK_EXTERNAL_RX_STATUS / _BUFFER in mav.h): one per link,
// allocated statically, zero-initialised (= parser idle).
#include "mavlink/mav.h"

mavlink_status_t m_mavlink_status[MAVLINK_COMM_NUM_BUFFERS];
mavlink_message_t m_mavlink_buffer[MAVLINK_COMM_NUM_BUFFERS];
