// node_telemetry.cpp — the telemetry scheduler of mav::Node: one pass per update()
// and link in strict priority — HEARTBEAT (always keeps a frame's worth of budget in
// reserve), COMMAND_ACK, STATUSTEXT, PARAM_VALUE, then the streams at their rates. A
// frame is packed only when its largest encoding fits both the byte budget and the
// link's free transmit space, so the link never overflows.
#include "mavlink/node.h"

#include <cmath>
#include <cstring>

#include "mavlink/node_internal.h"
#include "mavlink/frames.h"
#include "mavlink/text.h"
#include "hal/flashmem.h"

namespace ah::mav {

namespace {

// radio rate parameter of each stream
const int kStreamRateParam[kStreamCount] = {
    AH_PARAM_TEL_HB_HZ,  AH_PARAM_TEL_SYS_HZ,   AH_PARAM_TEL_ATT_HZ,   AH_PARAM_TEL_LPOS_HZ, AH_PARAM_TEL_EST_HZ,
    AH_PARAM_TEL_JOINT_HZ, AH_PARAM_TEL_SERVO_HZ, AH_PARAM_TEL_BARO_HZ, AH_PARAM_TEL_IMU_HZ,
};

uint32_t period_from_hz(float hz)
{
    if (!(hz > 0)) return 0;
    const double p = 1e6 / hz;
    return p > 4.0e9 ? 4000000000u : static_cast<uint32_t>(p);
}

bool due(uint32_t now, uint32_t when)
{
    return static_cast<int32_t>(now - when) >= 0;
}

}  // namespace

AH_FLASHMEM void Node::configure_rates(Link &l)
{
    l.wake_known = false;
    const float usb_hz = params_.f(AH_PARAM_TEL_USB_HZ);
    for (int s = 0; s < kStreamCount; ++s) {
        const float radio_hz = params_.f(kStreamRateParam[s]);
        float hz = radio_hz;
        if (l.kind == LinkKind::Usb && s != kHeartbeat) hz = usb_hz;          // full rate for logging
        if (l.kind == LinkKind::Companion && s != kHeartbeat) hz = 0;         // the Pi asks for what it needs
        const uint32_t period = period_from_hz(hz);
        if (period != l.period_us[s]) l.next_due_us[s] = now_us_;  // a new rate starts now
        l.period_us[s] = period;
    }
    if (l.kind == LinkKind::Radio) {
        const uint32_t line_bytes_per_s = static_cast<uint32_t>(params_.i(AH_PARAM_RADIO_BAUD)) / 10u;  // 8N1
        const uint32_t rate = static_cast<uint32_t>(line_bytes_per_s * params_.f(AH_PARAM_TEL_RADIO_FRAC));
        uint32_t burst = rate / 4;  // a quarter second of traffic, but always room for the largest frame
        if (burst < MAVLINK_MAX_PACKET_LEN + 40) burst = MAVLINK_MAX_PACKET_LEN + 40;
        l.budget.set_rate(rate, burst);
    } else {
        l.budget.set_rate(0, 0);
    }
}

bool Node::pack_stream(Link &l, Stream s, mavlink_message_t &msg, uint32_t now_us)
{
    const VehicleInputs &in = *in_;
    const uint8_t ch = l.chan;
    const uint32_t t_ms = (now_us - boot_us_) / 1000u;
    switch (s) {
    case kHeartbeat: {
        uint8_t base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED;
        if (out_.armed) base |= MAV_MODE_FLAG_SAFETY_ARMED;
        if (out_.mode == kModeOffboard) base |= MAV_MODE_FLAG_GUIDED_ENABLED;
        if (params_.i(AH_PARAM_HIL_ENABLE) == 1) base |= MAV_MODE_FLAG_HIL_ENABLED;
        uint8_t state = out_.armed ? MAV_STATE_ACTIVE : MAV_STATE_STANDBY;
        if (out_.armed && fs_.active != 0) state = MAV_STATE_CRITICAL;
        if (out_.armed && out_.level_descent) state = MAV_STATE_EMERGENCY;  // flying without its estimator
        mavlink_msg_heartbeat_pack_chan(sysid_, compid_, ch, &msg, MAV_TYPE_QUADROTOR, MAV_AUTOPILOT_GENERIC, base,
                                        mode_wire(l, out_.mode), state);  // gcs_modes.cpp
        return true;
    }
    case kSysStatus: {
        uint32_t present = in.sensors.present | MAV_SYS_STATUS_AHRS | MAV_SYS_STATUS_PREARM_CHECK;
        uint32_t enabled = in.sensors.enabled | MAV_SYS_STATUS_AHRS | MAV_SYS_STATUS_PREARM_CHECK;
        uint32_t health = in.sensors.healthy & ~(MAV_SYS_STATUS_AHRS | MAV_SYS_STATUS_SENSOR_BATTERY);
        if (in.estimator.converged && !in.estimator.diverged && !(fs_.active & kFsEstimator)) health |= MAV_SYS_STATUS_AHRS;
        if (in.battery.valid) {
            present |= MAV_SYS_STATUS_SENSOR_BATTERY;
            enabled |= MAV_SYS_STATUS_SENSOR_BATTERY;
            if (!(fs_.active & kFsBattery)) health |= MAV_SYS_STATUS_SENSOR_BATTERY;
        }
        if (fs_.active == 0) health |= MAV_SYS_STATUS_PREARM_CHECK;
        if (fs_.active & (kFsImuLost | kFsStuck))
            health &= ~(MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_3D_ACCEL | MAV_SYS_STATUS_SENSOR_3D_GYRO2 |
                        MAV_SYS_STATUS_SENSOR_3D_ACCEL2);
        if (cam_seen_) {
            present |= MAV_SYS_STATUS_SENSOR_VISION_POSITION;
            enabled |= MAV_SYS_STATUS_SENSOR_VISION_POSITION;
            if (!(fs_.active & kFsCamera)) health |= MAV_SYS_STATUS_SENSOR_VISION_POSITION;
        }
        if (params_.f(AH_PARAM_GF_MAX_DIST) > 0 || params_.f(AH_PARAM_GF_MAX_ALT) > 0 || mstore_.fence_zones.n_zones > 0) {
            present |= MAV_SYS_STATUS_GEOFENCE;
            enabled |= MAV_SYS_STATUS_GEOFENCE;
            if (!(fs_.active & kFsGeofence)) health |= MAV_SYS_STATUS_GEOFENCE;
        }
        const uint32_t rx_all = l.c.rx_frames + l.c.rx_bad_crc;
        const uint16_t drop = rx_all ? static_cast<uint16_t>((10000ull * l.c.rx_bad_crc) / rx_all) : 0;
        const uint16_t mv = in.battery.valid ? static_cast<uint16_t>(std::lround(in.battery.voltage_v * 1000.0f)) : UINT16_MAX;
        const int16_t ca = in.battery.current_a >= 0 ? static_cast<int16_t>(std::lround(in.battery.current_a * 100.0f)) : -1;
        // errors_count1 carries the active AH_FAILSAFE bits (GCS loss has no sensor bit),
        // errors_count2 the failed sensor-bus transfers, errors_count3 those with SDA stuck low
        const auto sat16 = [](uint32_t v) { return static_cast<uint16_t>(v > 0xFFFFu ? 0xFFFFu : v); };
        mavlink_msg_sys_status_pack_chan(sysid_, compid_, ch, &msg, present, enabled, health, in.cpu_load_permille, mv, ca,
                                         in.battery.remaining_pct, drop, static_cast<uint16_t>(l.c.rx_bad_crc),
                                         fs_.active, sat16(in.sensors.i2c_errors), sat16(in.sensors.i2c_bus_stuck), 0, 0,
                                         0, 0);
        return true;
    }
    case kAttitude: {
        float q[4], w[3];
        quat_enu_flu_to_ned_frd(in.estimator.q, q);
        flu_to_frd(in.estimator.omega, w);
        const float zero[4] = {0, 0, 0, 0};
        mavlink_msg_attitude_quaternion_pack_chan(sysid_, compid_, ch, &msg, t_ms, q[0], q[1], q[2], q[3], w[0], w[1], w[2],
                                                  zero);
        return true;
    }
    case kLocalPosition: {
        float p[3], v[3];
        enu_to_ned(in.estimator.pos, p);
        enu_to_ned(in.estimator.vel, v);
        mavlink_msg_local_position_ned_pack_chan(sysid_, compid_, ch, &msg, t_ms, p[0], p[1], p[2], v[0], v[1], v[2]);
        return true;
    }
    case kEstimatorHealth: {
        float ps[3], as[3];
        for (int k = 0; k < 3; ++k) {
            ps[k] = static_cast<float>(in.estimator.pos_std[k]);
            as[k] = static_cast<float>(in.estimator.att_std[k]);
        }
        uint16_t flags = 0;
        if (in.estimator.converged) flags |= AH_EST_CONVERGED;
        if (in.estimator.diverged || (fs_.active & kFsEstimator)) flags |= AH_EST_DIVERGED;
        if (in.estimator.camera_fused) flags |= AH_EST_CAMERA_FUSED;
        mavlink_msg_ah_estimator_health_pack_chan(sysid_, compid_, ch, &msg, now_us - boot_us_, ps, as,
                                                  static_cast<float>(in.estimator.innovation_ratio), flags,
                                                  static_cast<uint8_t>(fs_.active));  // the low 8 causes
        return true;
    }
    case kJointState: {
        float p[2], v[2], e[2], t[2];
        for (int k = 0; k < 2; ++k) {
            p[k] = static_cast<float>(in.joints.position[k]);
            v[k] = static_cast<float>(in.joints.velocity[k]);
            e[k] = static_cast<float>(in.joints.effort[k]);
            t[k] = static_cast<float>(out_.joint_target[k]);
        }
        mavlink_msg_ah_joint_state_pack_chan(sysid_, compid_, ch, &msg, now_us - boot_us_, p, v, e, t,
                                             in.joints.torque_enabled, in.joints.health, in.joints.bus_status,
                                             in.joints.found_baud, in.joints.found_id);
        return true;
    }
    case kServoOutput: {
        const uint16_t *e = in.esc_pulse_us;
        mavlink_msg_servo_output_raw_pack_chan(sysid_, compid_, ch, &msg, now_us - boot_us_, 0, e[0], e[1], e[2], e[3], 0, 0,
                                               0, 0, 0, 0, 0, 0, 0, 0, 0, 0);
        return true;
    }
    case kScaledPressure: {
        const int16_t tc = static_cast<int16_t>(std::lround(in.baro.temperature_c * 100.0));
        mavlink_msg_scaled_pressure_pack_chan(sysid_, compid_, ch, &msg, t_ms, static_cast<float>(in.baro.pressure_hpa), 0.0f,
                                              tc, 0);
        return true;
    }
    case kHighresImu: {
        float a[3], g[3], m[3];
        flu_to_frd(in.imu.accel, a);
        flu_to_frd(in.imu.gyro, g);
        flu_to_frd(in.imu.mag, m);
        const uint64_t t = in.imu.time_us ? in.imu.time_us : static_cast<uint64_t>(now_us - boot_us_);
        mavlink_msg_highres_imu_pack_chan(sysid_, compid_, ch, &msg, t, a[0], a[1], a[2], g[0], g[1], g[2], m[0], m[1], m[2],
                                          static_cast<float>(in.baro.pressure_hpa), 0.0f, 0.0f,
                                          static_cast<float>(in.imu.temperature_c), 0x1FFu | 0x200u | 0x1000u, 0);
        return true;
    }
    default:
        return false;
    }
}

bool Node::tx_queued(const Link &l) const
{
    if (l.ack_n != 0 || l.text_n != 0 || l.timesync_pending || l.serial_pending || l.param_pending.any() ||
        l.param_list_next >= 0 || l.link_stats_pending || l.mission_pending || l.g.queued())
        return true;
    for (int s = 0; s < kStreamCount; ++s) {
        if (l.oneshot[s]) return true;
    }
    return false;
}

uint32_t Node::next_wake(const Link &l, uint32_t now_us) const
{
    int32_t min_dt = INT32_MAX;
    for (int s = 0; s < kStreamCount; ++s) {
        if (l.period_us[s] == 0) continue;
        const int32_t dt = static_cast<int32_t>(l.next_due_us[s] - now_us);  // <= 0: due now
        if (dt < min_dt) min_dt = dt;
    }
    global_streams_wake(l, now_us, &min_dt);
    return now_us + static_cast<uint32_t>(min_dt > 0 ? min_dt : 0);
}

void Node::schedule_changed()
{
    for (int k = 0; k < n_links_; ++k) links_[k].wake_known = false;
}

// Most passes of a link have nothing queued and no stream due (the companion link's
// all but one a second): then the pass only refills the budget. A full pass runs
// otherwise, and notes when its next stream falls due.
void Node::service_tx(Link &l, uint32_t now_us)
{
    l.budget.refill(now_us);
    if (l.wake_known && !due(now_us, l.wake_us) && !tx_queued(l)) return;
    service_tx_pass(l, now_us);
    l.wake_us = next_wake(l, now_us);
    l.wake_known = true;
}

void Node::service_tx_pass(Link &l, uint32_t now_us)
{
    mavlink_message_t msg;
    // 1. HEARTBEAT: budget reserved for it, so only a full transmit buffer delays it
    if (l.period_us[kHeartbeat] && due(now_us, l.next_due_us[kHeartbeat])) {
        if (fits(l, MAVLINK_MSG_ID_HEARTBEAT_LEN, false) && pack_stream(l, kHeartbeat, msg, now_us) && emit(l, msg)) {
            if (l.hb_sent && now_us - l.hb_last_us > l.c.hb_max_gap_us) l.c.hb_max_gap_us = now_us - l.hb_last_us;
            l.hb_sent = true;
            l.hb_last_us = now_us;
            l.next_due_us[kHeartbeat] += l.period_us[kHeartbeat];
            if (due(now_us, l.next_due_us[kHeartbeat])) l.next_due_us[kHeartbeat] = now_us + l.period_us[kHeartbeat];
        } else {
            ++l.c.tx_deferred;
        }
    }
    const bool limited = !l.budget.unlimited();
    // 2. command acknowledgements
    while (l.ack_n > 0 && fits(l, MAVLINK_MSG_ID_COMMAND_ACK_LEN, limited)) {
        const Ack &a = l.acks[0];
        mavlink_msg_command_ack_pack_chan(sysid_, compid_, l.chan, &msg, a.command, a.result, 0, 0, a.target_system,
                                          a.target_component);
        if (!emit(l, msg)) return;
        std::memmove(&l.acks[0], &l.acks[1], (l.ack_n - 1) * sizeof(Ack));
        --l.ack_n;
    }
    if (l.ack_n > 0) return;
    // 2b. TIMESYNC reply: tc1 is the clock camera stamps are aged against (hal micros, in ns)
    if (l.timesync_pending && fits(l, MAVLINK_MSG_ID_TIMESYNC_LEN, limited)) {
        mavlink_msg_timesync_pack_chan(sysid_, compid_, l.chan, &msg, static_cast<int64_t>(now_us) * 1000,
                                       l.timesync_ts1);
        if (emit(l, msg)) l.timesync_pending = false;
    }
    // 2c. the servo pass-through's reply (a ground tool is waiting for it)
    if (l.serial_pending && fits(l, MAVLINK_MSG_ID_SERIAL_CONTROL_LEN, limited)) {
        mavlink_msg_serial_control_pack_chan(sysid_, compid_, l.chan, &msg, kServoSerialDevice,
                                             SERIAL_CONTROL_FLAG_REPLY, 0, 0, l.serial_n, l.serial_data);
        if (!emit(l, msg)) return;
        l.serial_pending = false;
    }
    // 3. STATUSTEXT events
    const int cap = static_cast<int>(sizeof l.texts / sizeof l.texts[0]);
    while (l.text_n > 0 && fits(l, MAVLINK_MSG_ID_STATUSTEXT_LEN, limited)) {
        const Text &t = l.texts[l.text_head];
        mavlink_msg_statustext_pack_chan(sysid_, compid_, l.chan, &msg, t.severity, t.text, 0, 0);
        if (!emit(l, msg)) return;
        l.text_head = static_cast<uint8_t>((l.text_head + 1) % cap);
        --l.text_n;
    }
    if (l.text_n > 0) return;
    // 4. parameter values: single reads/sets first, then a running list transfer
    while (l.param_pending.any() && fits(l, MAVLINK_MSG_ID_PARAM_VALUE_LEN, limited)) {
        const int idx = l.param_pending.first();
        mavlink_msg_param_value_pack_chan(sysid_, compid_, l.chan, &msg, Params::def(idx).name, param_wire(l, idx),
                                          Params::wire_type(idx), static_cast<uint16_t>(Params::count()),
                                          static_cast<uint16_t>(idx));
        if (!emit(l, msg)) return;
        l.param_pending.clear(idx);
    }
    if (l.param_pending.any()) return;
    while (l.param_list_next >= 0 && fits(l, MAVLINK_MSG_ID_PARAM_VALUE_LEN, limited)) {
        const int idx = l.param_list_next;
        mavlink_msg_param_value_pack_chan(sysid_, compid_, l.chan, &msg, Params::def(idx).name, param_wire(l, idx),
                                          Params::wire_type(idx), static_cast<uint16_t>(Params::count()),
                                          static_cast<uint16_t>(idx));
        if (!emit(l, msg)) return;
        l.param_list_next = idx + 1 < Params::count() ? idx + 1 : -1;
    }
    if (l.param_list_next >= 0) return;
    // 5. link statistics on request
    if (l.link_stats_pending && fits(l, MAVLINK_MSG_ID_AH_LINK_STATS_LEN, limited)) {
        mavlink_msg_ah_link_stats_pack_chan(sysid_, compid_, l.chan, &msg, l.c.tx_bytes, l.c.tx_overflows, l.c.tx_deferred,
                                            l.c.rx_frames, l.c.rx_bad_crc, l.c.rx_bad_signature,
                                            static_cast<uint16_t>(l.budget.bytes_per_s()),
                                            static_cast<uint8_t>(&l - links_), l.signing_on ? 1 : 0);
        if (emit(l, msg)) l.link_stats_pending = false;
    }
    // 5b. mission status on change / request (the application paces it)
    if (l.mission_pending && fits(l, MAVLINK_MSG_ID_AH_MISSION_STATUS_LEN, limited)) {
        const MissionStatus &m = mission_status_;
        mavlink_msg_ah_mission_status_pack_chan(sysid_, compid_, l.chan, &msg, now_us - boot_us_, m.load_mass, m.phase,
                                                m.abort_cause, m.flags);
        if (emit(l, msg)) l.mission_pending = false;
    }
    gcs_service_tx(l, limited);  // 5c. identity, standard modes, MAVFTP refusals
    // 6. telemetry streams in priority order; the first one that does not fit stops
    //    the rest, so a short budget always goes to the more important streams
    for (int s = kSysStatus; s < kStreamCount; ++s) {
        const bool is_due = l.period_us[s] != 0 && due(now_us, l.next_due_us[s]);
        if (!is_due && !l.oneshot[s]) continue;
        if (!fits(l, kStreamMsgLen[s], limited)) {
            if (!l.deferred[s]) ++l.c.tx_deferred;
            l.deferred[s] = true;
            break;
        }
        if (!pack_stream(l, static_cast<Stream>(s), msg, now_us) || !emit(l, msg)) break;
        l.deferred[s] = false;
        l.oneshot[s] = false;
        if (is_due) {
            l.next_due_us[s] += l.period_us[s];
            if (due(now_us, l.next_due_us[s])) l.next_due_us[s] = now_us + l.period_us[s];
        }
    }
    global_streams_tx(l, now_us, limited);  // 7. GLOBAL_POSITION_INT, ATTITUDE, ... (gcs_global.cpp)
}

void Node::send_hil_actuator_controls(uint64_t time_usec, const float controls[16])
{
    mavlink_message_t msg;
    uint8_t mode = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_HIL_ENABLED;
    if (out_.armed) mode |= MAV_MODE_FLAG_SAFETY_ARMED;
    for (int k = 0; k < n_links_; ++k) {
        Link &l = links_[k];
        if (l.kind != LinkKind::Usb || !fits(l, MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS_LEN, false)) continue;
        mavlink_msg_hil_actuator_controls_pack_chan(sysid_, compid_, l.chan, &msg, time_usec, controls, mode,
                                                    HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP);
        (void)emit(l, msg);
    }
}

}  // namespace ah::mav
