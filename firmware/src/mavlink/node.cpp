// node.cpp — see node.h. Receive: generated parser per channel, signing checked by
// the library against our policy callback; dispatch by message id. Transmit: one
// pass per update() and link in strict priority — HEARTBEAT (always keeps a frame's
// worth of budget in reserve), COMMAND_ACK, STATUSTEXT, PARAM_VALUE, then telemetry
// streams. A frame is packed only when its largest encoding fits both the byte
// budget and the link's free transmit space, so the link never overflows.
#include "mavlink/node.h"

#include <cmath>
#include <cstring>

#include "mavlink/command_check.h"
#include "mavlink/frames.h"
#include "mavlink/geofence.h"
#include "mavlink/text.h"

namespace ah::mav {
namespace {


constexpr uint8_t kModeManual = AH_MODE_MANUAL, kModeHold = AH_MODE_HOLD, kModeLand = AH_MODE_LAND,
                  kModeOffboard = AH_MODE_OFFBOARD;
constexpr uint32_t kTimestampSaveUs = 60000000;   // persist the signing timestamp once a minute
constexpr uint16_t kForceMagic = 21196;           // MAV_CMD_COMPONENT_ARM_DISARM param2 "force"

const uint32_t kStreamMsgId[kStreamCount] = {
    MAVLINK_MSG_ID_HEARTBEAT,        MAVLINK_MSG_ID_SYS_STATUS,          MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
    MAVLINK_MSG_ID_LOCAL_POSITION_NED, MAVLINK_MSG_ID_AH_ESTIMATOR_HEALTH, MAVLINK_MSG_ID_AH_JOINT_STATE,
    MAVLINK_MSG_ID_SERVO_OUTPUT_RAW, MAVLINK_MSG_ID_SCALED_PRESSURE,     MAVLINK_MSG_ID_HIGHRES_IMU,
};
// radio rate parameter of each stream
const int kStreamRateParam[kStreamCount] = {
    AH_PARAM_TEL_HB_HZ,  AH_PARAM_TEL_SYS_HZ,   AH_PARAM_TEL_ATT_HZ,   AH_PARAM_TEL_LPOS_HZ, AH_PARAM_TEL_EST_HZ,
    AH_PARAM_TEL_JOINT_HZ, AH_PARAM_TEL_SERVO_HZ, AH_PARAM_TEL_BARO_HZ, AH_PARAM_TEL_IMU_HZ,
};

// With signing enforced on a link, every frame must be signed (MAVLink 2 message
// signing: "accept unsigned" is a per-system choice; here it is never). A HEARTBEAT
// is no exception: an unsigned one from anyone in radio range would otherwise keep
// the GCS-loss failsafe from firing. The library counts nothing itself: rx_byte does.
bool accept_unsigned(const mavlink_status_t *, uint32_t) { return false; }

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

const char *mode_name(uint8_t m)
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

const char *set_result_text(ParamSetResult r)
{
    switch (r) {
    case ParamSetResult::UnknownName: return "unknown";
    case ParamSetResult::WrongType: return "wrong type";
    case ParamSetResult::OutOfRange: return "out of range";
    case ParamSetResult::NotFinite: return "not finite";
    case ParamSetResult::UsbOnly: return "USB only";
    case ParamSetResult::NotAllowed: return "not one of its allowed values";
    default: return "ok";
    }
}

}  // namespace

// ------------------------------------------------------------------ set-up
ParamLoadResult Node::init(Storage *storage, const NodeConfig &cfg, uint32_t now_us)
{
    storage_ = storage;
    cfg_ = cfg;
    const ParamLoadResult r = params_.load(storage);
    ++params_gen_;  // loaded or defaults: either way new values for the consumers
    sysid_ = static_cast<uint8_t>(params_.i(AH_PARAM_SYSID_THISMAV));
    n_links_ = 0;
    std::memset(&streams_, 0, sizeof streams_);
    out_ = CommandOutputs();
    fs_ = FailsafeState();
    fs_land_latched_ = false;
    gcs_seen_ = false;
    cam_seen_ = false;
    now_us_ = boot_us_ = ts_saved_us_ = now_us;
    return r;
}

int Node::add_link(comm::ByteLink *io, LinkKind kind, uint8_t chan, uint32_t now_us)
{
    if (io == nullptr || n_links_ >= kMaxLinks || chan >= MAVLINK_COMM_NUM_BUFFERS) return -1;
    for (int k = 0; k < n_links_; ++k) {
        if (links_[k].chan == chan) return -1;
    }
    Link &l = links_[n_links_];
    l = Link();
    l.io = io;
    l.kind = kind;
    l.chan = chan;
    std::memset(&m_mavlink_status[chan], 0, sizeof m_mavlink_status[chan]);
    std::memset(&m_mavlink_buffer[chan], 0, sizeof m_mavlink_buffer[chan]);
    m_mavlink_status[chan].signing_streams = &streams_;
    l.signing.link_id = chan;
    l.signing.accept_unsigned_callback = accept_unsigned;
    l.signing.timestamp = params_.sign_timestamp();
    configure_line(l);
    configure_rates(l);
    l.budget.reset(now_us);
    for (int s = 0; s < kStreamCount; ++s) l.next_due_us[s] = now_us + 1000u * static_cast<uint32_t>(s);
    l.hb_last_us = now_us;
    configure_signing(l);
    return n_links_++;
}

void Node::configure_line(Link &l)
{
    l.line_change_due_us = 0;
    int idx = -1;
    if (l.kind == LinkKind::Radio) idx = AH_PARAM_RADIO_BAUD;
    if (l.kind == LinkKind::Companion) idx = AH_PARAM_COMP_BAUD;
    if (idx < 0) return;
    const uint32_t want = static_cast<uint32_t>(params_.i(idx));
    if (l.io->baud() != want && !l.io->set_baud(want)) {
        l.io->set_baud(static_cast<uint32_t>(Params::def(idx).def));  // a rate the UART can make
    }
}

void Node::configure_rates(Link &l)
{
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

void Node::configure_signing(Link &l)
{
    // signing is enforced on the radio once a key exists and SIGN_RADIO = 1; the USB
    // link (physical access) and the Pi's wired UART stay open
    l.signing_on = l.kind == LinkKind::Radio && params_.has_key() && params_.i(AH_PARAM_SIGN_RADIO) == 1;
    std::memcpy(l.signing.secret_key, params_.key(), 32);
    l.signing.flags = l.signing_on ? MAVLINK_SIGNING_FLAG_SIGN_OUTGOING : 0;
    if (l.signing.timestamp < params_.sign_timestamp()) l.signing.timestamp = params_.sign_timestamp();
    m_mavlink_status[l.chan].signing = l.signing_on ? &l.signing : nullptr;
}

// ------------------------------------------------------------------ main pass
void Node::update(uint32_t now_us, const VehicleInputs &in)
{
    const uint32_t dt = now_us - now_us_;
    now_us_ = now_us;
    in_ = &in;
    // the signing clock runs with local time (10 us units) and never goes back
    uint64_t ts = params_.sign_timestamp() + dt / 10u;
    for (int k = 0; k < n_links_; ++k) {
        if (links_[k].signing.timestamp > ts) ts = links_[k].signing.timestamp;
    }
    params_.set_sign_timestamp(ts);
    for (int k = 0; k < n_links_; ++k) links_[k].signing.timestamp = ts;

    for (int k = 0; k < n_links_; ++k) poll_rx(links_[k], now_us);
    run_failsafe(now_us);
    gcs_update(now_us);

    bool any_signing = false;
    for (int k = 0; k < n_links_; ++k) any_signing = any_signing || links_[k].signing_on;
    if (any_signing && now_us - ts_saved_us_ >= kTimestampSaveUs) {
        ts_saved_us_ = now_us;
        (void)params_.save(storage_);
    }
    for (int k = 0; k < n_links_; ++k) {
        service_tx(links_[k], now_us);
        Link &l = links_[k];
        if (l.line_change_due_us != 0 && static_cast<int32_t>(now_us - l.line_change_due_us) >= 0) configure_line(l);
    }
    in_ = nullptr;
}

void Node::poll_rx(Link &l, uint32_t now_us)
{
    uint8_t buf[128];
    // bounded work per pass: at most 4 chunks (512 bytes) per link; re-scans add at
    // most one frame length per failed candidate frame
    for (int chunk = 0; chunk < 4; ++chunk) {
        const size_t n = l.io->read(buf, sizeof buf);
        for (size_t k = 0; k < n; ++k) {
            rx_byte(l, buf[k], now_us);
            while (l.rescan_head < l.rescan_n) rx_byte(l, l.rescan[l.rescan_head++], now_us);
            l.rescan_head = l.rescan_n = 0;
        }
        if (n < sizeof buf) break;
    }
}

void Node::rx_byte(Link &l, uint8_t b, uint32_t now_us)
{
    mavlink_status_t &ps = m_mavlink_status[l.chan];
    const bool was_idle = ps.parse_state <= MAVLINK_PARSE_STATE_IDLE;
    mavlink_message_t msg;
    mavlink_status_t st;
    uint8_t r = mavlink_frame_char(l.chan, b, &msg, &st);
    if (was_idle) l.window_n = 0;
    if (!was_idle || ps.parse_state > MAVLINK_PARSE_STATE_IDLE || r != MAVLINK_FRAMING_INCOMPLETE) {
        if (l.window_n < sizeof l.window) l.window[l.window_n++] = b;
    }
    // the library lets a badly signed frame through when its id may come unsigned;
    // a frame that carries a signature must verify all the same
    if (r == MAVLINK_FRAMING_OK && l.signing_on && (msg.incompat_flags & MAVLINK_IFLAG_SIGNED) &&
        l.signing.last_status != MAVLINK_SIGNING_STATUS_OK) {
        r = MAVLINK_FRAMING_BAD_SIGNATURE;
    }
    if (r == MAVLINK_FRAMING_OK) {
        l.window_n = 0;
        ++l.c.rx_frames;
        if (rx_observer_ != nullptr) rx_observer_(rx_observer_ctx_, static_cast<int>(&l - links_), msg);
        handle(l, msg, now_us);
    } else if (r == MAVLINK_FRAMING_BAD_SIGNATURE) {
        ++l.c.rx_bad_signature;
        // a signed frame whose signature fails may be a truncated frame that took the
        // next frame's first bytes as its signature, or garbage whose CRC held by
        // chance: either way a real frame can start inside it, so it is parsed again
        // from the byte after its start. An unsigned frame refused on a signed link
        // passed its CRC and is whole: re-scanning it would only start false frames
        // at the 0xFD / 0xFE bytes of its own header and payload
        if (msg.incompat_flags & MAVLINK_IFLAG_SIGNED) requeue_window(l);
        l.window_n = 0;
    } else if (r == MAVLINK_FRAMING_BAD_CRC || (!was_idle && ps.parse_state <= MAVLINK_PARSE_STATE_IDLE)) {
        // the candidate failed (bad CRC or an impossible length): a real frame may
        // start inside it, so its bytes after the false start are parsed again,
        // ahead of what is still waiting in the re-scan buffer
        if (r == MAVLINK_FRAMING_BAD_CRC) ++l.c.rx_bad_crc;
        requeue_window(l);
        l.window_n = 0;
    }
}

void Node::requeue_window(Link &l)
{
    if (l.window_n <= 1) return;
    // window bytes came from the re-scan buffer or from later input, so the new
    // pending set (window after its first byte + what was still pending) never
    // exceeds one frame length
    uint8_t next[MAVLINK_MAX_PACKET_LEN];
    uint16_t n = 0;
    for (uint16_t k = 1; k < l.window_n && n < sizeof next; ++k) next[n++] = l.window[k];
    for (uint16_t k = l.rescan_head; k < l.rescan_n && n < sizeof next; ++k) next[n++] = l.rescan[k];
    std::memcpy(l.rescan, next, n);
    l.rescan_head = 0;
    l.rescan_n = n;
}

// ------------------------------------------------------------------ receive
void Node::handle(Link &l, const mavlink_message_t &msg, uint32_t now_us)
{
    switch (msg.msgid) {
    case MAVLINK_MSG_ID_HEARTBEAT: {
        if (mavlink_msg_heartbeat_get_type(&msg) == MAV_TYPE_GCS) {
            gcs_seen_ = true;
            gcs_last_us_ = now_us;
        }
        break;
    }
    case MAVLINK_MSG_ID_TIMESYNC: {
        // MAVLink time synchronisation: a request (tc1 = 0) is answered with this clock in tc1 and
        // its ts1 echoed; the companion stamps VISION_POSITION_ESTIMATE on our clock with it
        mavlink_timesync_t t;
        mavlink_msg_timesync_decode(&msg, &t);
        if (t.tc1 == 0) {
            l.timesync_ts1 = t.ts1;
            l.timesync_pending = true;
        }
        break;
    }
    case MAVLINK_MSG_ID_PARAM_REQUEST_LIST: {
        mavlink_param_request_list_t r;
        mavlink_msg_param_request_list_decode(&msg, &r);
        if (target_is_us(r.target_system)) l.param_list_next = 0;
        break;
    }
    case MAVLINK_MSG_ID_PARAM_REQUEST_READ: {
        mavlink_param_request_read_t r;
        mavlink_msg_param_request_read_decode(&msg, &r);
        if (!target_is_us(r.target_system)) break;
        const int idx = r.param_index >= 0 ? r.param_index : Params::find(r.param_id);
        if (idx >= 0 && idx < Params::count()) l.param_pending.set(idx);
        break;
    }
    case MAVLINK_MSG_ID_SERIAL_CONTROL: {
        // pass-through to the servo bus, from a USB ground tool only (never the radio)
        mavlink_serial_control_t r;
        mavlink_msg_serial_control_decode(&msg, &r);
        if (r.flags & SERIAL_CONTROL_FLAG_REPLY) break;
        if (l.kind != LinkKind::Usb || r.device != kServoSerialDevice || r.count > sizeof r.data) {
            ++l.c.rx_refused;
            break;
        }
        SerialControlRequest &q = out_.serial;
        q.fresh = true;
        q.link = static_cast<int8_t>(&l - links_);
        q.flags = r.flags;
        q.timeout_ms = r.timeout;
        q.baudrate = r.baudrate;
        q.count = r.count;
        std::memcpy(q.data, r.data, r.count);
        break;
    }
    case MAVLINK_MSG_ID_PARAM_SET:
        handle_param_set(l, msg);
        break;
    case MAVLINK_MSG_ID_COMMAND_LONG:
        handle_command(l, msg, now_us);
        break;
    case MAVLINK_MSG_ID_COMMAND_INT:
        handle_command_int(l, msg, now_us);
        break;
    case MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED: {
        mavlink_set_position_target_local_ned_t s;
        mavlink_msg_set_position_target_local_ned_decode(&msg, &s);
        if (!target_is_us(s.target_system) || s.coordinate_frame != MAV_FRAME_LOCAL_NED) {
            ++l.c.rx_refused;
            break;
        }
        const float p[3] = {s.x, s.y, s.z}, v[3] = {s.vx, s.vy, s.vz};
        PositionSetpoint sp;
        ned_to_enu(p, sp.pos);
        ned_to_enu(v, sp.vel);
        sp.yaw = yaw_ned_to_enu(s.yaw);
        sp.type_mask = s.type_mask;
        sp.time_us = now_us;
        bool finite = std::isfinite(sp.yaw) || (s.type_mask & POSITION_TARGET_TYPEMASK_YAW_IGNORE);
        for (int k = 0; k < 3; ++k) {
            if (!(s.type_mask & (POSITION_TARGET_TYPEMASK_X_IGNORE << k))) finite = finite && std::isfinite(sp.pos[k]);
            if (!(s.type_mask & (POSITION_TARGET_TYPEMASK_VX_IGNORE << k))) finite = finite && std::isfinite(sp.vel[k]);
        }
        if (!finite) {
            ++l.c.rx_refused;
            break;
        }
        {
            TextBuf why;  // geofence and setpoint limits: refused with the reason
            const bool has_pos = (s.type_mask & 7u) != 7u, has_vel = (s.type_mask & 0x38u) != 0x38u;
            if (!fence_allows_setpoint(fence_config(), home_, sp.pos, has_pos, sp.vel, has_vel, why)) {
                ++l.c.rx_refused;
                queue_text(l, MAV_SEVERITY_WARNING, why.c_str());
                break;
            }
        }
        sp.valid = true;
        out_.setpoint = sp;
        break;
    }
    case MAVLINK_MSG_ID_VISION_POSITION_ESTIMATE: {
        mavlink_vision_position_estimate_t v;
        mavlink_msg_vision_position_estimate_decode(&msg, &v);
        const float p[3] = {v.x, v.y, v.z};
        if (!(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.roll) &&
              std::isfinite(v.pitch) && std::isfinite(v.yaw))) {
            ++l.c.rx_refused;
            break;
        }
        CameraPose c;
        ned_to_enu(p, c.pos);
        euler_ned_frd_to_quat_enu_flu(v.roll, v.pitch, v.yaw, c.q);
        // covariance: upper triangle of the 6x6 (x y z roll pitch yaw), row-major;
        // diagonal position terms at 0, 6, 11; NaN first element = unknown
        if (std::isfinite(v.covariance[0]) && std::isfinite(v.covariance[6]) && std::isfinite(v.covariance[11])) {
            c.pos_var[0] = v.covariance[6];
            c.pos_var[1] = v.covariance[0];
            c.pos_var[2] = v.covariance[11];
        }
        c.time_us = v.usec;
        c.reset_counter = v.reset_counter;
        c.fresh = true;
        cam_seen_ = true;  // the camera-loss failsafe watches the arrivals
        cam_last_us_ = now_us;
        out_.camera = c;
        break;
    }
    case MAVLINK_MSG_ID_LANDING_TARGET: {
        // the pallet from the companion's markers; only a position in the local frame is used
        mavlink_landing_target_t t;
        mavlink_msg_landing_target_decode(&msg, &t);
        if (!t.position_valid || t.frame != MAV_FRAME_LOCAL_NED) break;
        const float p[3] = {t.x, t.y, t.z};
        bool finite = true;
        for (int k = 0; k < 3; ++k) finite = finite && std::isfinite(p[k]);
        for (int k = 0; k < 4; ++k) finite = finite && std::isfinite(t.q[k]);
        const double qn = static_cast<double>(t.q[0]) * t.q[0] + static_cast<double>(t.q[1]) * t.q[1] +
                          static_cast<double>(t.q[2]) * t.q[2] + static_cast<double>(t.q[3]) * t.q[3];
        if (!finite || !(qn > 0.5 && qn < 1.5)) {
            ++l.c.rx_refused;
            break;
        }
        SeenPallet &sp = out_.seen_pallet;
        ned_to_enu(p, sp.pos);
        // heading of the pallet's x axis in NED from its quaternion (ZYX yaw), then ENU
        const double w = t.q[0], x = t.q[1], y = t.q[2], z = t.q[3];
        sp.yaw = yaw_ned_to_enu(std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)));
        sp.time_us = now_us;
        sp.valid = true;
        break;
    }
    case MAVLINK_MSG_ID_SETUP_SIGNING: {
        mavlink_setup_signing_t s;
        mavlink_msg_setup_signing_decode(&msg, &s);
        if (!target_is_us(s.target_system)) break;
        if (l.kind != LinkKind::Usb) {  // the key never travels over the air
            ++l.c.rx_refused;
            queue_text(l, MAV_SEVERITY_WARNING, "SETUP_SIGNING refused: USB only");
            break;
        }
        params_.set_key(s.secret_key, s.initial_timestamp);
        (void)params_.save(storage_);
        for (int k = 0; k < n_links_; ++k) configure_signing(links_[k]);
        statustext(MAV_SEVERITY_NOTICE, params_.has_key() ? "Signing key set" : "Signing key cleared");
        break;
    }
    case MAVLINK_MSG_ID_AH_JOINT_TARGET: {
        mavlink_ah_joint_target_t t;
        mavlink_msg_ah_joint_target_decode(&msg, &t);
        if (!target_is_us(t.target_system)) break;
        bool ok = true;
        for (int k = 0; k < 2; ++k) {
            ok = ok && std::isfinite(t.position[k]) && t.position[k] >= cfg_.joint_min[k] &&
                 t.position[k] <= cfg_.joint_max[k];
        }
        if (!ok) {
            ++l.c.rx_refused;
            break;
        }
        for (int k = 0; k < 2; ++k) out_.joint_target[k] = t.position[k];
        break;
    }
    case MAVLINK_MSG_ID_AH_PICK_PLACE_MISSION: {
        // stored as received; the application validates it (mission rules) and answers
        mavlink_ah_pick_place_mission_t m;
        mavlink_msg_ah_pick_place_mission_decode(&msg, &m);
        if (!target_is_us(m.target_system)) break;
        MissionUpload u;
        for (int k = 0; k < 3; ++k) {
            u.pallet[k] = m.pallet[k];
            u.place[k] = m.place[k];
        }
        u.pallet_yaw = m.pallet_yaw;
        u.cruise_alt = m.cruise_alt;
        u.carry_alt = m.carry_alt;
        u.pallet_mass = m.pallet_mass;
        u.speed_xy = m.speed_xy;
        u.fresh = true;
        out_.mission = u;
        break;
    }
    case MAVLINK_MSG_ID_HIL_SENSOR:
        handle_hil_sensor(l, msg);
        break;
    case MAVLINK_MSG_ID_AH_HIL_JOINT_SENSOR: {
        if (l.kind != LinkKind::Usb || params_.i(AH_PARAM_HIL_ENABLE) != 1) {
            ++l.c.rx_refused;
            break;
        }
        mavlink_ah_hil_joint_sensor_t j;
        mavlink_msg_ah_hil_joint_sensor_decode(&msg, &j);
        for (int k = 0; k < 2; ++k) {
            out_.hil.joint_pos[k] = j.position[k];
            out_.hil.joint_vel[k] = j.velocity[k];
            out_.hil.joint_effort[k] = j.effort[k];
        }
        out_.hil.joints_fresh = true;
        break;
    }
    default:
        gcs_handle(l, msg, now_us);  // gcs_*.cpp: SET_MODE, MAVFTP, ...
        break;
    }
}

void Node::handle_hil_sensor(Link &l, const mavlink_message_t &msg)
{
    if (l.kind != LinkKind::Usb || params_.i(AH_PARAM_HIL_ENABLE) != 1) {
        ++l.c.rx_refused;
        return;
    }
    mavlink_hil_sensor_t h;
    mavlink_msg_hil_sensor_decode(&msg, &h);
    HilInput &hil = out_.hil;
    // HIL_SENSOR is in the FRD body frame (HARDWARE.md 8.2); the stack works in FLU
    const float acc[3] = {h.xacc, h.yacc, h.zacc}, gyr[3] = {h.xgyro, h.ygyro, h.zgyro},
                mag[3] = {h.xmag, h.ymag, h.zmag};
    frd_to_flu(acc, hil.imu.accel);
    frd_to_flu(gyr, hil.imu.gyro);
    frd_to_flu(mag, hil.imu.mag);
    hil.imu.time_us = h.time_usec;
    hil.imu.temperature_c = h.temperature;
    hil.baro.pressure_hpa = h.abs_pressure;
    hil.baro.temperature_c = h.temperature;
    hil.fields_updated = h.fields_updated;
    hil.time_us = h.time_usec;
    hil.fresh = true;
}

void Node::handle_param_set(Link &l, const mavlink_message_t &msg)
{
    mavlink_param_set_t p;
    mavlink_msg_param_set_decode(&msg, &p);
    if (!target_is_us(p.target_system)) return;
    const int idx = Params::find(p.param_id);
    if (idx < 0) {
        TextBuf t;
        t.add("PARAM_SET ").add_n(p.param_id, 16).add(": no such parameter");
        queue_text(l, MAV_SEVERITY_WARNING, t.c_str());
        return;
    }
    param_client_encoding(l, idx, p.param_value, p.param_type);  // gcs_link.cpp
    const ParamSetResult r = params_.set_from_wire(idx, p.param_value, p.param_type, l.kind == LinkKind::Radio);
    if (r != ParamSetResult::Ok) {
        // the protocol wants the current (unchanged) value echoed, plus the reason
        l.param_pending.set(idx);
        const ah_param_def_t &d = Params::def(idx);
        TextBuf t;
        t.add(d.name).add(" refused: ").add(set_result_text(r));
        if (r == ParamSetResult::OutOfRange) {
            const int dec = d.type == 9 ? 3 : 0;
            t.add(" [").add_num(d.min, dec).add(",").add_num(d.max, dec).add("]");
        }
        queue_text(l, MAV_SEVERITY_WARNING, t.c_str());
        return;
    }
    param_changed(idx);
}

ParamSetResult Node::set_param(int index, float wire, uint8_t wire_type)
{
    const ParamSetResult r = params_.set_from_wire(index, wire, wire_type, false);
    if (r == ParamSetResult::Ok) param_changed(index);
    return r;
}

ParamSetResult Node::set_param_int(int index, int32_t value)
{
    if (index < 0 || index >= Params::count()) return ParamSetResult::UnknownName;
    if (Params::def(index).type == MAV_PARAM_TYPE_REAL32) return ParamSetResult::WrongType;
    // byte-wise in the float's 4 bytes (HARDWARE.md 8.2), as a ground station sends it
    const uint32_t u = static_cast<uint32_t>(value);
    float wire;
    std::memcpy(&wire, &u, sizeof wire);
    return set_param(index, wire, Params::def(index).type);
}

void Node::param_changed(int idx)
{
    ++params_gen_;
    (void)params_.save(storage_);
    if (idx == AH_PARAM_SIGN_RADIO) {
        for (int k = 0; k < n_links_; ++k) configure_signing(links_[k]);
    }
    const bool rates = idx == AH_PARAM_RADIO_BAUD || idx == AH_PARAM_TEL_RADIO_FRAC || idx == AH_PARAM_TEL_USB_HZ ||
                       std::strncmp(Params::def(idx).name, "TEL_", 4) == 0;
    const bool line = idx == AH_PARAM_RADIO_BAUD || idx == AH_PARAM_COMP_BAUD;
    for (int k = 0; k < n_links_; ++k) {
        Link &l = links_[k];
        if (rates) configure_rates(l);
        l.param_pending.set(idx);  // every link hears the new value
        // the new line rate once the echo (and what is queued before it) has left at
        // the old one: 128 bytes of 10 bits, plus 50 ms
        if (line && l.io->baud() != 0) {
            const uint32_t old_baud = l.io->baud();
            l.line_change_due_us = (now_us_ + 50000u + static_cast<uint32_t>(1280000000ull / old_baud)) | 1u;
        }
    }
}

uint8_t Node::try_arm(char *why, size_t why_n, bool force)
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

bool Node::serial_control_reply(int link, const uint8_t *data, uint8_t n)
{
    if (link < 0 || link >= n_links_ || n > sizeof links_[link].serial_data) return false;
    Link &l = links_[link];
    if (l.serial_pending) return false;
    std::memcpy(l.serial_data, data, n);
    l.serial_n = n;
    l.serial_pending = true;
    return true;
}

void Node::report_mission(const MissionStatus &s)
{
    mission_status_ = s;
    for (int k = 0; k < n_links_; ++k) links_[k].mission_pending = true;
}

void Node::set_armed(bool armed, const char *why)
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

void Node::handle_command(Link &l, const mavlink_message_t &msg, uint32_t)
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
uint8_t Node::preflight_calibration(Link &l, const mavlink_command_long_t &c)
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

// ------------------------------------------------------------------ failsafes
// run_failsafe, fence_config and report_failsafe: node_failsafe.cpp

// ------------------------------------------------------------------ transmit
void Node::queue_ack(Link &l, uint16_t command, uint8_t result, const mavlink_message_t &req)
{
    if (l.ack_n >= 4) {  // oldest ACK lost; the sender re-sends on timeout
        std::memmove(&l.acks[0], &l.acks[1], 3 * sizeof(Ack));
        l.ack_n = 3;
    }
    l.acks[l.ack_n++] = Ack{command, result, req.sysid, req.compid};
}

void Node::queue_text(Link &l, uint8_t severity, const char *text)
{
    const int cap = static_cast<int>(sizeof l.texts / sizeof l.texts[0]);
    if (l.text_n >= cap) {
        ++l.c.text_dropped;
        return;
    }
    Text &t = l.texts[(l.text_head + l.text_n) % cap];
    t.severity = severity;
    size_t n = 0;
    while (n < 50 && text[n] != '\0') {
        t.text[n] = text[n];
        ++n;
    }
    t.text[n] = '\0';
    ++l.text_n;
}

void Node::statustext(uint8_t severity, const char *text)
{
    for (int k = 0; k < n_links_; ++k) queue_text(links_[k], severity, text);
}

bool Node::fits(Link &l, uint32_t msgid, bool reserve_heartbeat) const
{
    const mavlink_msg_entry_t *e = mavlink_get_msg_entry(msgid);
    const uint32_t sig = l.signing_on ? MAVLINK_SIGNATURE_BLOCK_LEN : 0u;
    const uint32_t need = (e ? e->max_msg_len : 255u) + MAVLINK_NUM_NON_PAYLOAD_BYTES + sig;
    const uint32_t hb = reserve_heartbeat ? MAVLINK_MSG_ID_HEARTBEAT_LEN + MAVLINK_NUM_NON_PAYLOAD_BYTES + sig : 0u;
    if (need + hb > l.io->tx_space()) return false;
    return l.budget.unlimited() || l.budget.available() >= need + hb;
}

void Node::tally(Link &l, uint32_t msgid, uint32_t bytes)
{
    for (int k = 0; k < l.tally_n; ++k) {
        if (l.tally[k].msgid == msgid) {
            ++l.tally[k].frames;
            l.tally[k].bytes += bytes;
            return;
        }
    }
    if (l.tally_n < kMaxTally) l.tally[l.tally_n++] = MsgTally{msgid, 1, bytes};
}

bool Node::emit(Link &l, mavlink_message_t &msg)
{
    uint8_t buf[MAVLINK_MAX_PACKET_LEN];
    const uint16_t n = mavlink_msg_to_send_buffer(buf, &msg);
    if (n > l.io->tx_space() || l.io->write(buf, n) != n) {
        ++l.c.tx_overflows;
        --m_mavlink_status[l.chan].current_tx_seq;  // the frame never left: no gap in seq
        return false;
    }
    l.budget.consume(n);
    l.c.tx_bytes += n;
    ++l.c.tx_frames;
    tally(l, msg.msgid, n);
    return true;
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
        if (fs_.active & (kFsImuLost | kFsStuck)) health &= ~(MAV_SYS_STATUS_SENSOR_3D_GYRO | MAV_SYS_STATUS_SENSOR_3D_ACCEL);
        if (cam_seen_) {
            present |= MAV_SYS_STATUS_SENSOR_VISION_POSITION;
            enabled |= MAV_SYS_STATUS_SENSOR_VISION_POSITION;
            if (!(fs_.active & kFsCamera)) health |= MAV_SYS_STATUS_SENSOR_VISION_POSITION;
        }
        if (params_.f(AH_PARAM_GF_MAX_DIST) > 0 || params_.f(AH_PARAM_GF_MAX_ALT) > 0) {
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

void Node::service_tx(Link &l, uint32_t now_us)
{
    l.budget.refill(now_us);
    mavlink_message_t msg;
    // 1. HEARTBEAT: budget reserved for it, so only a full transmit buffer delays it
    if (l.period_us[kHeartbeat] && due(now_us, l.next_due_us[kHeartbeat])) {
        if (fits(l, MAVLINK_MSG_ID_HEARTBEAT, false) && pack_stream(l, kHeartbeat, msg, now_us) && emit(l, msg)) {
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
    while (l.ack_n > 0 && fits(l, MAVLINK_MSG_ID_COMMAND_ACK, limited)) {
        const Ack &a = l.acks[0];
        mavlink_msg_command_ack_pack_chan(sysid_, compid_, l.chan, &msg, a.command, a.result, 0, 0, a.target_system,
                                          a.target_component);
        if (!emit(l, msg)) return;
        std::memmove(&l.acks[0], &l.acks[1], (l.ack_n - 1) * sizeof(Ack));
        --l.ack_n;
    }
    if (l.ack_n > 0) return;
    // 2b. TIMESYNC reply: tc1 is the clock camera stamps are aged against (hal micros, in ns)
    if (l.timesync_pending && fits(l, MAVLINK_MSG_ID_TIMESYNC, limited)) {
        mavlink_msg_timesync_pack_chan(sysid_, compid_, l.chan, &msg, static_cast<int64_t>(now_us) * 1000,
                                       l.timesync_ts1);
        if (emit(l, msg)) l.timesync_pending = false;
    }
    // 2c. the servo pass-through's reply (a ground tool is waiting for it)
    if (l.serial_pending && fits(l, MAVLINK_MSG_ID_SERIAL_CONTROL, limited)) {
        mavlink_msg_serial_control_pack_chan(sysid_, compid_, l.chan, &msg, kServoSerialDevice,
                                             SERIAL_CONTROL_FLAG_REPLY, 0, 0, l.serial_n, l.serial_data);
        if (!emit(l, msg)) return;
        l.serial_pending = false;
    }
    // 3. STATUSTEXT events
    const int cap = static_cast<int>(sizeof l.texts / sizeof l.texts[0]);
    while (l.text_n > 0 && fits(l, MAVLINK_MSG_ID_STATUSTEXT, limited)) {
        const Text &t = l.texts[l.text_head];
        mavlink_msg_statustext_pack_chan(sysid_, compid_, l.chan, &msg, t.severity, t.text, 0, 0);
        if (!emit(l, msg)) return;
        l.text_head = static_cast<uint8_t>((l.text_head + 1) % cap);
        --l.text_n;
    }
    if (l.text_n > 0) return;
    // 4. parameter values: single reads/sets first, then a running list transfer
    while (l.param_pending.any() && fits(l, MAVLINK_MSG_ID_PARAM_VALUE, limited)) {
        const int idx = l.param_pending.first();
        mavlink_msg_param_value_pack_chan(sysid_, compid_, l.chan, &msg, Params::def(idx).name, param_wire(l, idx),
                                          Params::wire_type(idx), static_cast<uint16_t>(Params::count()),
                                          static_cast<uint16_t>(idx));
        if (!emit(l, msg)) return;
        l.param_pending.clear(idx);
    }
    if (l.param_pending.any()) return;
    while (l.param_list_next >= 0 && fits(l, MAVLINK_MSG_ID_PARAM_VALUE, limited)) {
        const int idx = l.param_list_next;
        mavlink_msg_param_value_pack_chan(sysid_, compid_, l.chan, &msg, Params::def(idx).name, param_wire(l, idx),
                                          Params::wire_type(idx), static_cast<uint16_t>(Params::count()),
                                          static_cast<uint16_t>(idx));
        if (!emit(l, msg)) return;
        l.param_list_next = idx + 1 < Params::count() ? idx + 1 : -1;
    }
    if (l.param_list_next >= 0) return;
    // 5. link statistics on request
    if (l.link_stats_pending && fits(l, MAVLINK_MSG_ID_AH_LINK_STATS, limited)) {
        mavlink_msg_ah_link_stats_pack_chan(sysid_, compid_, l.chan, &msg, l.c.tx_bytes, l.c.tx_overflows, l.c.tx_deferred,
                                            l.c.rx_frames, l.c.rx_bad_crc, l.c.rx_bad_signature,
                                            static_cast<uint16_t>(l.budget.bytes_per_s()),
                                            static_cast<uint8_t>(&l - links_), l.signing_on ? 1 : 0);
        if (emit(l, msg)) l.link_stats_pending = false;
    }
    // 5b. mission status on change / request (the application paces it)
    if (l.mission_pending && fits(l, MAVLINK_MSG_ID_AH_MISSION_STATUS, limited)) {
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
        if (!fits(l, kStreamMsgId[s], limited)) {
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
        if (l.kind != LinkKind::Usb || !fits(l, MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS, false)) continue;
        mavlink_msg_hil_actuator_controls_pack_chan(sysid_, compid_, l.chan, &msg, time_usec, controls, mode,
                                                    HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP);
        (void)emit(l, msg);
    }
}

}  // namespace ah::mav
