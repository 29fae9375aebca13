// command_check.h — the parameters a COMMAND_LONG must carry before its handler may
// read them (MAVLink command protocol: a command whose needed parameter is NaN or out
// of its domain is answered MAV_RESULT_DENIED, one the vehicle does not implement
// MAV_RESULT_UNSUPPORTED; the reason goes out as a STATUSTEXT).
//
// Only the commands listed in command_check.cpp are judged here; a command not
// listed passes to its handler untouched (a new handler checks its own parameters).
#pragma once

#include <cstdint>

#include "mavlink/mav.h"
#include "mavlink/text.h"

namespace ah::mav {

// MAV_RESULT_ACCEPTED when the handler may read the command's parameters; otherwise
// the result to send back and the reason, e.g. "CMD 512 denied: param1 NaN".
uint8_t check_command_params(const mavlink_command_long_t &c, TextBuf &why);

// The text for a command nothing handles: "CMD 31000 unsupported".
void unsupported_text(uint16_t command, TextBuf &why);

}  // namespace ah::mav
