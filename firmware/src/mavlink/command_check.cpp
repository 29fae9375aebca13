// command_check.cpp — see command_check.h. The domains are those of common.xml and
// aerohook.xml for each command's parameters.
#include "mavlink/command_check.h"

#include <cmath>
#include "hal/flashmem.h"

namespace ah::mav {
namespace {

enum Domain : uint8_t {
    kAny,       // unused: ignored (MAVLink allows NaN / 0 in unused parameters)
    kFinite,    // a number
    kInteger,   // a whole number (message ids, enum values, flags)
    kNonNeg,    // a number >= 0
    kBool,      // exactly 0 or 1
};

struct Rule {
    uint16_t command;
    Domain p[7];
};

// clang-format off
constexpr Rule kRules[] = {
    // param2 (21196 = force) may be NaN: "not set" for senders such as MAVSDK, i.e. no force
    {MAV_CMD_COMPONENT_ARM_DISARM,        {kBool, kAny, kAny, kAny, kAny, kAny, kAny}},
    // param2 may be PX4's whole custom_mode word (> 2^24, whole in a float): gcs_modes.cpp checks it
    {MAV_CMD_DO_SET_MODE,                 {kInteger, kNonNeg, kAny, kAny, kAny, kAny, kAny}},
    {MAV_CMD_AH_SET_JOINT_TARGET,         {kFinite, kFinite, kNonNeg, kAny, kAny, kAny, kAny}},
    {MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN,   {kInteger, kAny, kAny, kAny, kAny, kAny, kAny}},
    {MAV_CMD_SET_MESSAGE_INTERVAL,        {kInteger, kFinite, kAny, kAny, kAny, kAny, kAny}},
    {MAV_CMD_REQUEST_MESSAGE,             {kInteger, kAny, kAny, kAny, kAny, kAny, kAny}},
};
// clang-format on

AH_FLASHMEM const char *violation(Domain d, float v)
{
    if (d == kAny) return nullptr;
    if (std::isnan(v)) return "NaN";
    if (!std::isfinite(v)) return "infinite";
    if (d == kInteger && (std::fabs(v) > 16777216.0f || v != std::floor(v))) return "not an integer";
    if (d == kNonNeg && v < 0.0f) return "negative";
    if (d == kBool && v != 0.0f && v != 1.0f) return "not 0 or 1";
    return nullptr;
}

}  // namespace

AH_FLASHMEM uint8_t check_command_params(const mavlink_command_long_t &c, TextBuf &why)
{
    const float p[7] = {c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7};
    for (const Rule &r : kRules) {
        if (r.command != c.command) continue;
        for (int k = 0; k < 7; ++k) {
            const char *bad = violation(r.p[k], p[k]);
            if (bad == nullptr) continue;
            why.add("CMD ").add_num(c.command, 0).add(" denied: param").add_num(k + 1, 0).add(" ").add(bad);
            return MAV_RESULT_DENIED;
        }
        return MAV_RESULT_ACCEPTED;
    }
    return MAV_RESULT_ACCEPTED;  // not judged here
}

void unsupported_text(uint16_t command, TextBuf &why) { why.add("CMD ").add_num(command, 0).add(" unsupported"); }

}  // namespace ah::mav
