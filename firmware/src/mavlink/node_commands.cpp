// node_commands.cpp — the command handler of mav::Node: COMMAND_LONG / COMMAND_INT
// checked (command_check.h) and answered with COMMAND_ACK, arming and its checks,
// preflight calibration requests.
#include "mavlink/node.h"

#include <cmath>
#include <cstring>

#include "mavlink/node_internal.h"
#include "mavlink/command_check.h"
#include "mavlink/frames.h"
#include "mavlink/geofence.h"
#include "mavlink/text.h"
#include "hal/flashmem.h"

namespace ah::mav {

namespace {

constexpr uint16_t kForceMagic = 21196;           // MAV_CMD_COMPONENT_ARM_DISARM param2 "force"

AH_FLASHMEM const char *mode_name(uint8_t m)
{
    switch (m) {
    case kModeManual: return "MANUAL";
    case kModeHold: return "HOLD";
    case kModeLand: return "LAND";
    case kModeOffboard: return "OFFBOARD";
    case AH_MODE_MISSION: return "MISSION";
    case AH_MODE_RTL: return "RTL";
    default: return "?";
    }
}

}  // namespace

AH_FLASHMEM uint8_t Node::try_arm(char *why, size_t why_n, bool force)
{
    const VehicleInputs &in = *in_;
    const char *reason = nullptr;
    const uint32_t required = MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_3D_ACCEL;
    const uint32_t watched = in.sensors.present & in.sensors.enabled;
    const float batt_min = params_.f(AH_PARAM_ARM_BATT_MIN_V);
    if ((in.sensors.present & required) != required) {
        reason = "IMU missing";
    } else if ((watched & ~in.sensors.healthy) != 0) {
        reason = "sensor unhealthy";
    } else if (!in.estimator.converged || in.estimator.diverged) {
        reason = "estimator not converged";
    } else if (!(in.throttle_pct <= params_.f(AH_PARAM_ARM_THR_MAX))) {
        reason = "throttle not low";
    } else if (batt_min > 0 && !(in.battery.valid && in.battery.voltage_v >= batt_min)) {
        reason = "battery low";
    } else if (fs_.active != 0) {
        reason = "failsafe active";
    } else if (in.calibrating) {
        reason = "calibration running";
    } else if (in.motor_test_active) {
        reason = "motor test running";
    } else if (in.gyro_bias_pending) {
        reason = "gyro bias: keep the vehicle still";  // the power-on estimate (thesis 4.4)
    } else if (in.servo_passthrough) {
        reason = "servo pass-through active";
    } else if (in.esc_reset_lockout && !force) {
        // a reset in flight must not spin the rotors up by itself (an arm command
        // retried from before it); the force flag says a person means it
        reason = "watchdog reset (force-arm)";
    }
    if (reason == nullptr) return MAV_RESULT_ACCEPTED;
    TextBuf t;
    t.add("Arming denied: ").add(reason);
    size_t n = 0;
    for (const char *c = t.c_str(); *c != '\0' && n + 1 < why_n; ++c) why[n++] = *c;
    why[n] = '\0';
    return MAV_RESULT_DENIED;
}

void Node::disarm(const char *why) { set_armed(false, why); }

AH_FLASHMEM void Node::set_armed(bool armed, const char *why)
{
    if (out_.armed == armed) return;
    out_.armed = armed;
    if (!armed) {
        fs_land_latched_ = false;
        out_.level_descent = false;
        out_.mode = out_.pilot_mode;
    } else if (in_ != nullptr) {
        for (int k = 0; k < 3; ++k) home_[k] = in_->estimator.pos[k];  // the geofence's centre
    }
    TextBuf t;
    t.add(armed ? "Armed" : "Disarmed");
    if (why != nullptr) t.add(": ").add(why);
    statustext(armed ? MAV_SEVERITY_INFO : MAV_SEVERITY_NOTICE, t.c_str());
}

AH_FLASHMEM void Node::handle_command(Link &l, const mavlink_message_t &msg, uint32_t)
{
    mavlink_command_long_t c;
    mavlink_msg_command_long_decode(&msg, &c);
    if (!target_is_us(c.target_system)) return;
    uint8_t result = MAV_RESULT_UNSUPPORTED;
    TextBuf why;
    result = check_command_params(c, why);  // NaN / out-of-domain parameters never reach a handler
    if (result != MAV_RESULT_ACCEPTED) {
        queue_text(l, MAV_SEVERITY_WARNING, why.c_str());
        queue_ack(l, c.command, result, msg);
        return;
    }
    result = MAV_RESULT_UNSUPPORTED;
    switch (c.command) {
    case MAV_CMD_COMPONENT_ARM_DISARM: {
        if (c.param1 == 1.0f) {
            char why[51] = {};
            // force does not skip the other pre-arm checks: it only clears the ESC reset lockout
            const bool force = std::lround(c.param2) == kForceMagic;
            result = out_.armed ? static_cast<uint8_t>(MAV_RESULT_ACCEPTED) : try_arm(why, sizeof why, force);
            if (result == MAV_RESULT_ACCEPTED && !out_.armed && in_->esc_reset_lockout) {
                out_.clear_esc_reset_lockout = true;
                queue_text(l, MAV_SEVERITY_NOTICE, "ESC lockout after watchdog reset cleared");
            }
            if (result == MAV_RESULT_ACCEPTED) {
                set_armed(true, nullptr);
            } else {
                queue_text(l, MAV_SEVERITY_WARNING, why);
            }
        } else if (c.param1 == 0.0f) {
            const bool force = std::lround(c.param2) == kForceMagic;
            if (in_->airborne && !force) {
                result = MAV_RESULT_DENIED;
                queue_text(l, MAV_SEVERITY_WARNING, "Disarm denied: airborne");
            } else {
                result = MAV_RESULT_ACCEPTED;
                set_armed(false, "command");
            }
        } else {
            result = MAV_RESULT_DENIED;
        }
        break;
    }
    case MAV_CMD_DO_SET_MODE: {
        const long custom = (std::lround(c.param1) & MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
                                ? mode_from_wire(l, c.param2, c.param3, true) : -1;  // gcs_modes.cpp
        if (custom < 0) {
            result = MAV_RESULT_DENIED;
            why.add("Mode ").add_num(static_cast<double>(c.param2), 0).add(" unknown");
            queue_text(l, MAV_SEVERITY_WARNING, why.c_str());
        } else if (custom == AH_MODE_MISSION) {
            result = mission_start(l);
        } else if ((fs_.active & ~(kFsGcsHold | kFsServo)) != 0 && out_.armed) {
            result = MAV_RESULT_TEMPORARILY_REJECTED;  // a landing failsafe is running
            queue_text(l, MAV_SEVERITY_WARNING, "Mode change refused: failsafe");
        } else {
            out_.pilot_mode = static_cast<uint8_t>(custom);
            fs_land_latched_ = false;
            if (!(fs_.active & kFsGcsHold) || !out_.armed) out_.mode = out_.pilot_mode;
            result = MAV_RESULT_ACCEPTED;
            TextBuf t;
            t.add("Mode ").add(mode_name(out_.pilot_mode));
            queue_text(l, MAV_SEVERITY_INFO, t.c_str());
        }
        break;
    }
    case MAV_CMD_AH_SET_JOINT_TARGET: {
        const float q[2] = {c.param1, c.param2};
        bool ok = std::isfinite(c.param3) && c.param3 >= 0;
        for (int k = 0; k < 2; ++k) ok = ok && std::isfinite(q[k]) && q[k] >= cfg_.joint_min[k] && q[k] <= cfg_.joint_max[k];
        if (ok) {
            out_.joint_target[0] = q[0];
            out_.joint_target[1] = q[1];
            out_.joint_speed = c.param3;
            result = MAV_RESULT_ACCEPTED;
        } else {
            result = MAV_RESULT_DENIED;
            queue_text(l, MAV_SEVERITY_WARNING, "Joint target refused: out of limits");
        }
        break;
    }
    case MAV_CMD_MISSION_START:  // the standard mission (converted) and the shortcut's: one engine
    case MAV_CMD_AH_MISSION_START:
        result = mission_start(l);  // gcs_modes.cpp (also the mode change to MISSION)
        break;
    case MAV_CMD_AH_MISSION_ABORT: {
        if (in_->mission_active) {
            result = MAV_RESULT_ACCEPTED;
            out_.mission_cmd = MissionCommand::Abort;
        } else {
            result = MAV_RESULT_DENIED;
            queue_text(l, MAV_SEVERITY_WARNING, "Mission abort refused: none running");
        }
        break;
    }
    case MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: {
        if (std::lround(c.param1) != 1) {
            result = MAV_RESULT_UNSUPPORTED;  // only "reboot autopilot"
            queue_text(l, MAV_SEVERITY_WARNING, "Reboot: only param1 = 1 supported");
        } else if (out_.armed) {
            result = MAV_RESULT_DENIED;
            queue_text(l, MAV_SEVERITY_WARNING, "Reboot refused: armed");
        } else {
            result = MAV_RESULT_ACCEPTED;
            out_.reboot_requested = true;  // the main loop reboots once the ACK is out
        }
        break;
    }
    case MAV_CMD_PREFLIGHT_CALIBRATION:
        result = preflight_calibration(l, c);
        break;
    case MAV_CMD_DO_MOTOR_TEST: {
        // one motor, throttle in percent, disarmed only (a thrust stand); timeout 0 stops
        const long motor = std::lround(c.param1);
        const bool stop = c.param4 == 0.0f;
        if (out_.armed) {
            result = MAV_RESULT_DENIED;
            queue_text(l, MAV_SEVERITY_WARNING, "Motor test refused: armed");
        } else if (motor < 1 || motor > 4 || std::lround(c.param2) != MOTOR_TEST_THROTTLE_PERCENT ||
                   !(c.param3 >= 0.0f && c.param3 <= 100.0f) || !(c.param4 >= 0.0f && c.param4 <= 30.0f) ||
                   c.param5 > 1.0f) {
            result = MAV_RESULT_DENIED;
            queue_text(l, MAV_SEVERITY_WARNING, "Motor test refused: one motor 1-4, 0-100 %, <= 30 s");
        } else if (!stop && in_->calibrating) {
            result = MAV_RESULT_TEMPORARILY_REJECTED;
        } else {
            out_.motor_test.fresh = true;
            out_.motor_test.motor = static_cast<uint8_t>(motor);
            out_.motor_test.throttle_pct = stop ? 0.0f : c.param3;
            out_.motor_test.timeout_s = c.param4;
            result = MAV_RESULT_ACCEPTED;
        }
        break;
    }
    case MAV_CMD_SET_MESSAGE_INTERVAL:
    case MAV_CMD_REQUEST_MESSAGE: {
        const uint32_t id = static_cast<uint32_t>(std::lround(c.param1));
        int s = -1;
        for (int k = 0; k < kStreamCount; ++k) {
            if (kStreamMsgId[k] == id) s = k;
        }
        if (c.command == MAV_CMD_REQUEST_MESSAGE) {
            if (id == MAVLINK_MSG_ID_AH_LINK_STATS) {
                l.link_stats_pending = true;
                result = MAV_RESULT_ACCEPTED;
            } else if (id == MAVLINK_MSG_ID_AH_MISSION_STATUS) {
                l.mission_pending = true;
                result = MAV_RESULT_ACCEPTED;
            } else if (s >= 0) {
                l.oneshot[s] = true;
                result = MAV_RESULT_ACCEPTED;
            } else if (gcs_request_message(l, id, c.param2)) {
                result = MAV_RESULT_ACCEPTED;
            }
        } else if (s < 0) {
            result = global_interval(l, id, c.param2);  // gcs_global.cpp: GLOBAL_POSITION_INT, ATTITUDE, ...
        } else {
            const float iv = c.param2;
            if (iv == 0.0f) {
                configure_rates(l);  // back to the defaults
                result = MAV_RESULT_ACCEPTED;
            } else if (iv < 0.0f && s != kHeartbeat) {
                l.period_us[s] = 0;
                result = MAV_RESULT_ACCEPTED;
            } else if (iv >= 1000.0f && std::isfinite(iv)) {
                l.period_us[s] = iv > 4.0e9f ? 4000000000u : static_cast<uint32_t>(iv);
                l.next_due_us[s] = now_us_;
                result = MAV_RESULT_ACCEPTED;
            } else {
                result = MAV_RESULT_DENIED;
                queue_text(l, MAV_SEVERITY_WARNING, "Interval refused: not -1, 0 or >= 1000 us");
            }
        }
        if (result == MAV_RESULT_UNSUPPORTED) {
            why.add("Message ").add_num(static_cast<double>(id), 0).add(" not available");
            queue_text(l, MAV_SEVERITY_WARNING, why.c_str());
        }
        break;
    }
    default:
        result = gcs_command(l, c);  // gcs_*.cpp: identity, standard modes, take-off, land, RTL, ...
        if (result == MAV_RESULT_UNSUPPORTED) {
            unsupported_text(c.command, why);
            queue_text(l, MAV_SEVERITY_WARNING, why.c_str());
        }
        break;
    }
    queue_ack(l, c.command, result, msg);
}

// MAV_CMD_PREFLIGHT_CALIBRATION: param1 = 1 gyro, param2 = 1 magnetometer, param5 = 2
// level accelerometer (board level), param7 = 1 ESC end points (props off), one at a
// time; every parameter 0 cancels. The
// flight application runs the job (calibration/), reports progress in STATUSTEXT and
// stores the result in the CAL_* parameters.
AH_FLASHMEM uint8_t Node::preflight_calibration(Link &l, const mavlink_command_long_t &c)
{
    const float p[7] = {c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7};
    int set = 0;
    for (float v : p) set += v != 0.0f;
    if (set == 0) {  // cancel
        if (!in_->calibrating) return MAV_RESULT_DENIED;
        out_.calibration_request = 255;
        return MAV_RESULT_ACCEPTED;
    }
    uint8_t job = 0;
    if (set == 1 && p[0] == 1.0f) job = 1;
    else if (set == 1 && p[1] == 1.0f) job = 2;
    else if (set == 1 && p[4] == 2.0f) job = 3;
    else if (set == 1 && p[6] == 1.0f) job = 4;
    if (job == 0) {
        queue_text(l, MAV_SEVERITY_WARNING, set > 1 ? "Calibration: one at a time" : "Calibration: unsupported");
        return set > 1 ? MAV_RESULT_DENIED : MAV_RESULT_UNSUPPORTED;
    }
    if (out_.armed) {
        queue_text(l, MAV_SEVERITY_WARNING, "Calibration refused: armed");
        return MAV_RESULT_DENIED;
    }
    if (in_->calibrating) {
        queue_text(l, MAV_SEVERITY_WARNING, "Calibration refused: one is running");
        return MAV_RESULT_TEMPORARILY_REJECTED;
    }
    out_.calibration_request = job;
    return MAV_RESULT_ACCEPTED;
}

}  // namespace ah::mav
