// gcs_global.cpp — the global frame and the telemetry map-based ground stations
// expect (common.xml): an origin (ORIGIN_* parameters or SET_GPS_GLOBAL_ORIGIN) from
// which GLOBAL_POSITION_INT, GPS_GLOBAL_ORIGIN and HOME_POSITION follow (home: the
// origin until the vehicle arms, then where it armed, or MAV_CMD_DO_SET_HOME), plus
// EXTENDED_SYS_STATE, ATTITUDE, VFR_HUD and BATTERY_STATUS. DO_REPOSITION flies to a
// global position through the controller's setpoint.
#include <cmath>

#include "mavlink/frames.h"
#include "mavlink/node.h"
#include "mavlink/text.h"
#include "hal/flashmem.h"

namespace ah::mav {
namespace {

constexpr double kPi = 3.14159265358979323846;  // (M_PI is not standard C++)

enum Tel : uint8_t { kTelGlobal, kTelAttitude, kTelExtState, kTelHud, kTelBattery, kTelCount };
// radio periods [us]: about 140 bytes/s together, a sixth of a 9600-baud APC220
const uint32_t kRadioPeriodUs[kTelCount] = {1000000, 1000000, 1000000, 1000000, 5000000};
const uint32_t kTelMsgId[kTelCount] = {MAVLINK_MSG_ID_GLOBAL_POSITION_INT, MAVLINK_MSG_ID_ATTITUDE,
                                       MAVLINK_MSG_ID_EXTENDED_SYS_STATE, MAVLINK_MSG_ID_VFR_HUD,
                                       MAVLINK_MSG_ID_BATTERY_STATUS};
const uint32_t kTelMsgLen[kTelCount] = {MAVLINK_MSG_ID_GLOBAL_POSITION_INT_LEN, MAVLINK_MSG_ID_ATTITUDE_LEN,
                                        MAVLINK_MSG_ID_EXTENDED_SYS_STATE_LEN, MAVLINK_MSG_ID_VFR_HUD_LEN,
                                        MAVLINK_MSG_ID_BATTERY_STATUS_LEN};

// MAV_RESULT_COMMAND_UNSUPPORTED_MAV_FRAME: value 9 of MAV_RESULT in current
// common.xml, newer than the XML this build generates from
constexpr uint8_t kResultUnsupportedFrame = 9;

bool due_at(uint32_t now, uint32_t when) { return static_cast<int32_t>(now - when) >= 0; }

}  // namespace

AH_FLASHMEM void Node::global_load_origin()
{
    origin_.lat_e7 = params_.i(AH_PARAM_ORIGIN_LAT_E7);
    origin_.lon_e7 = params_.i(AH_PARAM_ORIGIN_LON_E7);
    origin_.alt_mm = static_cast<int32_t>(std::lround(params_.f(AH_PARAM_ORIGIN_ALT_M) * 1000.0f));
    origin_.valid = origin_.lat_e7 != 0 || origin_.lon_e7 != 0;
    schedule_changed();  // the global position stream runs only with an origin
    gcs_.params_gen = params_gen_;
    for (int k = 0; k < n_links_; ++k) links_[k].g.origin = links_[k].g.home = origin_.valid;
}

bool Node::global_handle(Link &l, const mavlink_message_t &msg)
{
    if (msg.msgid != MAVLINK_MSG_ID_SET_GPS_GLOBAL_ORIGIN) return false;
    mavlink_set_gps_global_origin_t o;
    mavlink_msg_set_gps_global_origin_decode(&msg, &o);
    if (!target_is_us(o.target_system)) return true;
    if (set_param_int(AH_PARAM_ORIGIN_LAT_E7, o.latitude) != ParamSetResult::Ok ||
        set_param_int(AH_PARAM_ORIGIN_LON_E7, o.longitude) != ParamSetResult::Ok ||
        set_param(AH_PARAM_ORIGIN_ALT_M, o.altitude * 1e-3f, MAV_PARAM_TYPE_REAL32) != ParamSetResult::Ok) {
        ++l.c.rx_refused;
        return true;
    }
    global_load_origin();  // and announce it (GPS_GLOBAL_ORIGIN on every link)
    return true;
}

AH_FLASHMEM uint8_t Node::reposition(Link &l, int32_t lat_e7, int32_t lon_e7, bool has_xy, float z, uint8_t frame)
{
    if (!out_.armed) return MAV_RESULT_DENIED;
    double p[3] = {in_->estimator.pos[0], in_->estimator.pos[1], in_->estimator.pos[2]};
    double q[3];
    if (has_xy || std::isfinite(z)) {
        if (!frame_to_enu(origin_, frame, lat_e7, lon_e7, std::isfinite(z) ? z : 0.0f, q)) {
            return kResultUnsupportedFrame;
        }
        if (has_xy) p[0] = q[0], p[1] = q[1];
        if (std::isfinite(z)) p[2] = q[2];
    }
    TextBuf why;  // judged as an offboard position setpoint is: refused with the reason
    const double no_vel[3] = {0, 0, 0};
    if (!fence_allows_setpoint(fence_config(), home_, p, true, no_vel, false, why)) {
        queue_text(l, MAV_SEVERITY_WARNING, why.c_str());
        return MAV_RESULT_DENIED;
    }
    const uint8_t r = set_mode_checked(l, AH_MODE_OFFBOARD);
    if (r == MAV_RESULT_ACCEPTED) command_setpoint(p);
    return r;
}

AH_FLASHMEM uint8_t Node::global_command(Link &l, const mavlink_command_long_t &c, bool *handled)
{
    *handled = true;
    switch (c.command) {
    case MAV_CMD_DO_REPOSITION: {
        // COMMAND_LONG: param5 / 6 latitude / longitude [deg], param7 altitude AMSL
        // (NaN: keep); COMMAND_INT arrives in handle_command_int with degE7 intact
        const bool xy = std::isfinite(c.param5) && std::isfinite(c.param6);
        const int32_t lat = xy ? static_cast<int32_t>(std::lround(c.param5 * 1e7)) : 0;
        const int32_t lon = xy ? static_cast<int32_t>(std::lround(c.param6 * 1e7)) : 0;
        return reposition(l, lat, lon, xy, c.param7, MAV_FRAME_GLOBAL_INT);
    }
    case MAV_CMD_DO_SET_HOME: {
        if (std::lround(c.param1) == 1) {  // use the current position
            for (int k = 0; k < 3; ++k) gcs_.home[k] = in_->estimator.pos[k];
        } else {
            double h[3];
            const int32_t lat = static_cast<int32_t>(std::lround(c.param5 * 1e7));
            const int32_t lon = static_cast<int32_t>(std::lround(c.param6 * 1e7));
            if (!std::isfinite(c.param5) || !std::isfinite(c.param6) || !std::isfinite(c.param7) ||
                !frame_to_enu(origin_, MAV_FRAME_GLOBAL_INT, lat, lon, c.param7, h)) {
                return MAV_RESULT_DENIED;
            }
            for (int k = 0; k < 3; ++k) gcs_.home[k] = h[k];
        }
        gcs_.home_set = true;
        for (int k = 0; k < n_links_; ++k) links_[k].g.home = true;
        return MAV_RESULT_ACCEPTED;
    }
    case MAV_CMD_GET_HOME_POSITION:
        return global_request(l, MAVLINK_MSG_ID_HOME_POSITION) ? MAV_RESULT_ACCEPTED : MAV_RESULT_DENIED;
    default:
        *handled = false;
        return MAV_RESULT_UNSUPPORTED;
    }
}

AH_FLASHMEM bool Node::global_request(Link &l, uint32_t id)
{
    if (id == MAVLINK_MSG_ID_HOME_POSITION) return origin_.valid && (l.g.home = true);
    if (id == MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN) return origin_.valid && (l.g.origin = true);
    for (int s = 0; s < kTelCount; ++s) {
        if (kTelMsgId[s] == id) {
            l.g.tel_next_us[s] = now_us_;  // send now, then at its rate
            return true;
        }
    }
    return false;
}

bool Node::global_tx(Link &l, bool limited)
{
    mavlink_message_t msg;
    const uint64_t t_us = now_us_ - boot_us_;
    if (l.g.origin) {
        if (!fits(l, MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN_LEN, limited)) return false;
        mavlink_msg_gps_global_origin_pack_chan(sysid_, compid_, l.chan, &msg, origin_.lat_e7, origin_.lon_e7,
                                                origin_.alt_mm, t_us);
        if (!emit(l, msg)) return false;
        l.g.origin = false;
    }
    if (l.g.home && origin_.valid) {
        if (!fits(l, MAVLINK_MSG_ID_HOME_POSITION_LEN, limited)) return false;
        int32_t lat, lon, alt;
        enu_to_global(origin_, gcs_.home, &lat, &lon, &alt);
        float ned[3];
        enu_to_ned(gcs_.home, ned);
        const float q[4] = {1, 0, 0, 0};
        mavlink_msg_home_position_pack_chan(sysid_, compid_, l.chan, &msg, lat, lon, alt, ned[0], ned[1], ned[2], q, 0,
                                            0, 0, t_us);
        if (!emit(l, msg)) return false;
    }
    l.g.home = false;
    return true;
}

// MAV_CMD_SET_MESSAGE_INTERVAL for one of these streams (param2 [us]: 0 the default
// rate, -1 off, >= 1000 that interval); UNSUPPORTED for any other message.
AH_FLASHMEM uint8_t Node::global_interval(Link &l, uint32_t id, float interval_us)
{
    for (int s = 0; s < kTelCount; ++s) {
        if (kTelMsgId[s] != id) continue;
        if (interval_us == 0.0f) {
            l.g.tel_period_us[s] = 0;
        } else if (interval_us < 0.0f) {
            l.g.tel_period_us[s] = UINT32_MAX;
        } else if (interval_us >= 1000.0f && std::isfinite(interval_us)) {
            l.g.tel_period_us[s] = interval_us > 4.0e9f ? 4000000000u : static_cast<uint32_t>(interval_us);
        } else {
            queue_text(l, MAV_SEVERITY_WARNING, "Interval refused: not -1, 0 or >= 1000 us");
            return MAV_RESULT_DENIED;
        }
        l.g.tel_next_us[s] = now_us_;  // the new rate starts now
        return MAV_RESULT_ACCEPTED;
    }
    return MAV_RESULT_UNSUPPORTED;
}

void Node::global_streams_wake(const Link &l, uint32_t now_us, int32_t *min_dt) const
{
    if (l.kind == LinkKind::Companion) return;
    for (int s = 0; s < kTelCount; ++s) {
        if (l.g.tel_period_us[s] == UINT32_MAX || (s == kTelGlobal && !origin_.valid)) continue;
        const int32_t dt = static_cast<int32_t>(l.g.tel_next_us[s] - now_us);  // <= 0: due (due_at)
        if (dt < *min_dt) *min_dt = dt;
    }
}

void Node::global_streams_tx(Link &l, uint32_t now_us, bool limited)
{
    if (l.kind == LinkKind::Companion) return;  // the Pi asks for what it needs
    const VehicleInputs &in = *in_;
    const uint32_t t_ms = (now_us - boot_us_) / 1000u;
    const float usb_hz = params_.f(AH_PARAM_TEL_USB_HZ);
    for (int s = 0; s < kTelCount; ++s) {
        if (l.g.tel_period_us[s] == UINT32_MAX || !due_at(now_us, l.g.tel_next_us[s])) continue;
        if (s == kTelGlobal && !origin_.valid) continue;
        if (!fits(l, kTelMsgLen[s], limited)) return;  // lowest priority: wait for budget
        mavlink_message_t msg;
        float qn[4];
        quat_enu_flu_to_ned_frd(in.estimator.q, qn);
        // NED/FRD Euler angles (ZYX) of q = w, x, y, z
        const float roll = std::atan2(2 * (qn[0] * qn[1] + qn[2] * qn[3]), 1 - 2 * (qn[1] * qn[1] + qn[2] * qn[2]));
        const float sp = 2 * (qn[0] * qn[2] - qn[3] * qn[1]);
        const float pitch = std::asin(sp > 1 ? 1 : sp < -1 ? -1 : sp);
        const float yaw = std::atan2(2 * (qn[0] * qn[3] + qn[1] * qn[2]), 1 - 2 * (qn[2] * qn[2] + qn[3] * qn[3]));
        const float heading_deg = std::fmod(yaw * 180.0f / static_cast<float>(kPi) + 360.0f, 360.0f);
        const double *v = in.estimator.vel;
        switch (s) {
        case kTelGlobal: {
            int32_t lat, lon, alt;
            enu_to_global(origin_, in.estimator.pos, &lat, &lon, &alt);
            const int32_t rel = static_cast<int32_t>(std::lround((in.estimator.pos[2] - gcs_.home[2]) * 1000.0));
            const auto cms = [](double mps) { return static_cast<int16_t>(std::lround(mps * 100.0)); };
            mavlink_msg_global_position_int_pack_chan(sysid_, compid_, l.chan, &msg, t_ms, lat, lon, alt, rel, cms(v[1]),
                                                      cms(v[0]), cms(-v[2]),
                                                      static_cast<uint16_t>(std::lround(heading_deg * 100.0f)) % 36000u);
            break;
        }
        case kTelAttitude: {
            float w[3];
            flu_to_frd(in.estimator.omega, w);
            mavlink_msg_attitude_pack_chan(sysid_, compid_, l.chan, &msg, t_ms, roll, pitch, yaw, w[0], w[1], w[2]);
            break;
        }
        case kTelExtState: {
            uint8_t landed = in.airborne ? MAV_LANDED_STATE_IN_AIR : MAV_LANDED_STATE_ON_GROUND;
            if (in.airborne && out_.mode == AH_MODE_LAND) landed = MAV_LANDED_STATE_LANDING;
            mavlink_msg_extended_sys_state_pack_chan(sysid_, compid_, l.chan, &msg, MAV_VTOL_STATE_UNDEFINED, landed);
            break;
        }
        case kTelHud: {
            int thr = 0;
            for (int k = 0; k < 4; ++k) thr += in.esc_pulse_us[k] > 1000 ? in.esc_pulse_us[k] - 1000 : 0;
            const float gs = static_cast<float>(std::hypot(v[0], v[1]));
            const float alt = static_cast<float>(in.estimator.pos[2] + origin_.alt_mm * 1e-3);
            mavlink_msg_vfr_hud_pack_chan(sysid_, compid_, l.chan, &msg, gs, gs, static_cast<int16_t>(heading_deg),
                                          static_cast<uint16_t>(thr / 40 > 100 ? 100 : thr / 40), alt,
                                          static_cast<float>(v[2]));
            break;
        }
        default: {  // battery: total voltage in cell 0, the others unknown (common.xml BATTERY_STATUS)
            uint16_t cells[10], ext[4] = {0, 0, 0, 0};
            for (uint16_t &c : cells) c = UINT16_MAX;
            cells[0] = in.battery.valid ? static_cast<uint16_t>(std::lround(in.battery.voltage_v * 1000.0f)) : UINT16_MAX;
            const int16_t ca = in.battery.current_a >= 0 ? static_cast<int16_t>(std::lround(in.battery.current_a * 100.0f)) : -1;
            const uint8_t charge = (fs_.active & kFsBattery) ? MAV_BATTERY_CHARGE_STATE_LOW : MAV_BATTERY_CHARGE_STATE_OK;
            mavlink_msg_battery_status_pack_chan(sysid_, compid_, l.chan, &msg, 0, MAV_BATTERY_FUNCTION_ALL,
                                                 MAV_BATTERY_TYPE_LIPO, INT16_MAX, cells, ca, -1, -1,
                                                 in.battery.remaining_pct, 0, charge, ext, 0, 0);
            break;
        }
        }
        if (!emit(l, msg)) return;
        uint32_t period = kRadioPeriodUs[s];
        if (l.kind == LinkKind::Usb && usb_hz > 0 && s <= kTelAttitude) period = static_cast<uint32_t>(1e6f / usb_hz);
        if (l.g.tel_period_us[s] != 0) period = l.g.tel_period_us[s];  // the client's SET_MESSAGE_INTERVAL
        l.g.tel_next_us[s] = now_us + period;
    }
}

}  // namespace ah::mav
