// hil_tap.cpp — the ground-station link with HIL frames spotted on the way in (hil_tap.h).
#include "hil_tap.h"

namespace ah::sitl {

void HilTap::pump()
{
    uint8_t buf[256];
    for (;;) {
        const size_t room = rx_.space() < sizeof buf ? rx_.space() : sizeof buf;
        if (room == 0) return;  // the firmware reads 1 kHz passes' worth; the rest waits in the link
        const size_t n = inner_.read(buf, room);
        if (n == 0) return;
        rx_.write(buf, n);
        for (size_t k = 0; k < n; ++k) {
            mavlink_message_t out;
            mavlink_status_t st;
            if (mavlink_frame_char_buffer(&msg_, &status_, buf[k], &out, &st) != MAVLINK_FRAMING_OK) continue;
            if (out.msgid == MAVLINK_MSG_ID_HIL_SENSOR) {
                mavlink_msg_hil_sensor_decode(&out, &sensor_);
                sensor_new_ = true;
            } else if (out.msgid == MAVLINK_MSG_ID_AH_HIL_JOINT_SENSOR) {
                mavlink_msg_ah_hil_joint_sensor_decode(&out, &joint_);
                joint_seen_ = true;
            }
        }
    }
}

bool HilTap::take_sensor(mavlink_hil_sensor_t *out)
{
    if (!sensor_new_) return false;
    *out = sensor_;
    sensor_new_ = false;
    return true;
}

bool HilTap::joints(mavlink_ah_hil_joint_sensor_t *out) const
{
    if (joint_seen_) *out = joint_;
    return joint_seen_;
}

}  // namespace ah::sitl
