// node_failsafe_text.cpp — the STATUSTEXT of each failsafe transition: "Failsafe: IMU
// lost, LEVEL DESCENT" when a cause rises (with the action then in force), "Failsafe
// cleared: camera lost" when one goes away. SYS_STATUS errors_count1 and the HEARTBEAT
// (MAV_STATE_CRITICAL / EMERGENCY, custom mode) carry the state between transitions.
#include "mavlink/node.h"
#include "mavlink/text.h"

namespace ah::mav {

void Node::report_failsafe(const FailsafeResult &r)
{
    for (int b = 0; b < kFsCauseCount; ++b) {
        const uint16_t bit = static_cast<uint16_t>(1u << b);
        if (r.raised & bit) {
            TextBuf t;
            t.add("Failsafe: ").add(failsafe_cause_name(b)).add(", ");
            t.add(bit == kFsServo ? "arm safe, mission abort" : failsafe_action_name(r.action));
            statustext(MAV_SEVERITY_CRITICAL, t.c_str());
        }
        if ((r.cleared & bit) && bit != kFsGcsLand) {  // GCS regained is said once, with the HOLD bit
            TextBuf t;
            t.add("Failsafe cleared: ").add(bit == kFsGcsHold ? "GCS regained" : failsafe_cause_name(b));
            statustext(MAV_SEVERITY_INFO, t.c_str());
        }
    }
}

}  // namespace ah::mav
