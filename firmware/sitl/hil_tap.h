// hil_tap.h — a ground-station link of the SITL binary with the HIL frames spotted on
// the way in. In HIL lockstep the simulator's HIL_SENSOR is the clock: the binary must
// see a frame arrive while the firmware's time stands still, before any pass runs, so
// it reads the link itself (pump), keeps the bytes for the firmware's MAVLink node in
// arrival order, and notes every HIL_SENSOR and AH_HIL_JOINT_SENSOR it parsed (with a
// parser state of its own, not one of the node's channels). Writes go straight through.
#pragma once

#include <cstddef>
#include <cstdint>

#include "comm/byte_link.h"
#include "hal/byte_ring.h"
#include "mavlink/mav.h"

namespace ah::sitl {

class HilTap final : public comm::ByteLink {
public:
    explicit HilTap(comm::ByteLink &inner) : inner_(inner) {}

    // Moves what the inner link received into the firmware's queue (as much as fits).
    void pump();
    // The newest HIL_SENSOR parsed since the last take (false: none).
    bool take_sensor(mavlink_hil_sensor_t *out);
    // The newest AH_HIL_JOINT_SENSOR parsed so far (false: none yet).
    bool joints(mavlink_ah_hil_joint_sensor_t *out) const;

    size_t read(uint8_t *buf, size_t n) override { return rx_.read(buf, n); }
    size_t write(const uint8_t *buf, size_t n) override { return inner_.write(buf, n); }
    size_t tx_space() const override { return inner_.tx_space(); }
    bool set_baud(uint32_t baud) override { return inner_.set_baud(baud); }
    uint32_t baud() const override { return inner_.baud(); }

private:
    comm::ByteLink &inner_;
    hal::ByteRing<8192> rx_;
    mavlink_message_t msg_{};
    mavlink_status_t status_{};
    mavlink_hil_sensor_t sensor_{};
    mavlink_ah_hil_joint_sensor_t joint_{};
    bool sensor_new_ = false, joint_seen_ = false;
};

}  // namespace ah::sitl
