// node.h — the vehicle's MAVLink 2 endpoint: one per firmware, up to kMaxLinks
// byte-stream links (APC220 radio, USB serial, Raspberry Pi UART). Per link: frame
// parsing (generated library), signing policy, a telemetry scheduler with a byte
// budget, and queued replies. Shared: parameters, arm state / mode, failsafes.
//
// The caller owns the clock: update(now_us, inputs) once per main-loop pass (in HIL
// lockstep now_us is the simulator's time_usec, see outputs().hil). Nothing here
// allocates; every buffer is a member.
#pragma once

#include <cstddef>
#include <cstdint>

#include "comm/byte_link.h"
#include "comm/tx_budget.h"
#include "mavlink/failsafe.h"
#include "mavlink/geofence.h"
#include "mavlink/gcs_mission.h"
#include "mavlink/gcs_state.h"
#include "mavlink/mav.h"
#include "mavlink/params.h"
#include "mavlink/storage.h"
#include "mavlink/vehicle_io.h"

namespace ah::mav {

enum class LinkKind : uint8_t { Radio, Usb, Companion };

// Telemetry streams in priority order (index 0 = most important).
enum Stream : uint8_t {
    kHeartbeat,
    kSysStatus,
    kAttitude,
    kLocalPosition,
    kEstimatorHealth,
    kJointState,
    kServoOutput,
    kScaledPressure,
    kHighresImu,
    kStreamCount
};

// PARAM_VALUE frames queued on a link, one bit per parameter index.
struct ParamMask {
    static constexpr int kBits = 128;
    uint64_t w[kBits / 64] = {};
    void set(int i) { w[i >> 6] |= 1ull << (i & 63); }
    void clear(int i) { w[i >> 6] &= ~(1ull << (i & 63)); }
    bool any() const
    {
        for (uint64_t v : w)
            if (v != 0) return true;
        return false;
    }
    int first() const  // lowest set index, -1 when empty
    {
        for (int k = 0; k < kBits / 64; ++k) {
            if (w[k] == 0) continue;
            int i = 0;
            while (!(w[k] & (1ull << i))) ++i;
            return 64 * k + i;
        }
        return -1;
    }
};
static_assert(AH_PARAM_COUNT <= ParamMask::kBits, "widen ParamMask for the parameter table");

struct LinkCounters {
    uint32_t tx_bytes = 0;
    uint32_t tx_frames = 0;
    uint32_t tx_overflows = 0;      // frames refused by the link (a scheduler bug if ever > 0)
    uint32_t tx_deferred = 0;       // stream frames postponed for lack of budget
    uint32_t text_dropped = 0;      // STATUSTEXT lost because the queue was full
    uint32_t rx_frames = 0;
    uint32_t rx_bad_crc = 0;
    uint32_t rx_bad_signature = 0;  // unsigned / wrong key / replayed, when signing is enforced
    uint32_t rx_refused = 0;        // good frames refused by policy (key set over the radio, ...)
    uint32_t hb_max_gap_us = 0;     // longest gap between two HEARTBEATs sent on this link
};

// Bytes sent per message id, for the link-budget report.
struct MsgTally {
    uint32_t msgid = 0;
    uint32_t frames = 0;
    uint32_t bytes = 0;
};

struct NodeConfig {
    double joint_min[2] = {-3.14159, -2.0944};  // rad; the lead fills these from ah_vehicle_t
    double joint_max[2] = {3.14159, 2.0944};
    uint32_t radio_fifo_bytes = 0;              // informational (link_stats)
    uint64_t uid = 0;                           // board serial for AUTOPILOT_VERSION (0: none)
};

// SERIAL_CONTROL device of the Dynamixel bus (the Teensy's Serial1 in the port plan).
constexpr uint8_t kServoSerialDevice = SERIAL_CONTROL_SERIAL1;

class Node {
public:
    static constexpr int kMaxLinks = 3;
    static constexpr int kMaxTally = 24;

    // storage may be null (defaults, nothing persisted). Returns how the parameters loaded.
    ParamLoadResult init(Storage *storage, const NodeConfig &cfg, uint32_t now_us);
    // Add a link; chan must be unique and < MAVLINK_COMM_NUM_BUFFERS. Returns its index or -1.
    int add_link(comm::ByteLink *io, LinkKind kind, uint8_t chan, uint32_t now_us);

    void update(uint32_t now_us, const VehicleInputs &in);

    // Called with every frame the receive path accepts (tests and the fuzzer check
    // each one independently); nullptr to stop.
    using RxObserver = void (*)(void *ctx, int link, const mavlink_message_t &msg);
    void set_rx_observer(RxObserver fn, void *ctx)
    {
        rx_observer_ = fn;
        rx_observer_ctx_ = ctx;
    }

    // HIL: the actuator outputs for the HIL_SENSOR frame with this time_usec, on every
    // USB link (lockstep: one reply per sensor frame), controls in -1..1.
    void send_hil_actuator_controls(uint64_t time_usec, const float controls[16]);
    // Disarm on the application's decision (a mission that has landed), with a reason.
    void disarm(const char *why);
    // Queue an AH_MISSION_STATUS with this content on every link (also what
    // MAV_CMD_REQUEST_MESSAGE for it sends later).
    void report_mission(const MissionStatus &s);
    // Queue a STATUSTEXT (MAV_SEVERITY) on every link.
    void statustext(uint8_t severity, const char *text);
    // Queue a SERIAL_CONTROL reply (flags REPLY) with n <= 70 bytes of the servo bus on
    // one link; false while the previous one has not left yet (call again later).
    bool serial_control_reply(int link, const uint8_t *data, uint8_t n);

    const CommandOutputs &outputs() const { return out_; }
    CommandOutputs &outputs_mut() { return out_; }  // the consumer clears the *fresh flags
    const Params &params() const { return params_; }
    // Changes whenever parameter values may have changed (init's load, an accepted
    // PARAM_SET, set_param): a consumer copies the values when it differs from the
    // one it saw last (cheap to poll every pass).
    uint32_t params_generation() const { return params_gen_; }
    // A set on the vehicle's own behalf (not from a link): the same checks as a
    // PARAM_SET over USB (type, finiteness, range), stored, and announced with
    // PARAM_VALUE on every link. wire is the PARAM_VALUE encoding (integers
    // byte-wise); set_param_int packs an integer for an integer parameter.
    ParamSetResult set_param(int index, float wire, uint8_t wire_type);
    ParamSetResult set_param_int(int index, int32_t value);
    const LinkCounters &counters(int link) const { return links_[link].c; }
    const MsgTally *tally(int link, int *n) const
    {
        *n = links_[link].tally_n;
        return links_[link].tally;
    }
    int link_count() const { return n_links_; }
    uint16_t failsafe_active() const { return fs_.active; }
    bool signing_enforced(int link) const { return links_[link].signing_on; }
    uint32_t budget_bytes_per_s(int link) const { return links_[link].budget.bytes_per_s(); }
    uint8_t sysid() const { return sysid_; }

private:
    struct Ack {
        uint16_t command;
        uint8_t result;
        uint8_t target_system, target_component;
    };
    struct Text {
        uint8_t severity;
        char text[51];
    };
    struct Link {
        comm::ByteLink *io = nullptr;
        LinkKind kind = LinkKind::Usb;
        uint8_t chan = 0;
        comm::TxBudget budget;
        uint32_t period_us[kStreamCount] = {};   // 0 = off
        uint32_t next_due_us[kStreamCount] = {};
        bool deferred[kStreamCount] = {};
        bool oneshot[kStreamCount] = {};         // REQUEST_MESSAGE for a stream
        Ack acks[4] = {};
        uint8_t ack_n = 0;
        Text texts[6] = {};
        uint8_t text_head = 0, text_n = 0;
        ParamMask param_pending;                 // bit i: send PARAM_VALUE i
        uint32_t line_change_due_us = 0;         // a new line rate, once the PARAM_VALUE echo has left (0: none)
        int param_list_next = -1;                // -1: no list transfer running
        bool link_stats_pending = false;
        bool mission_pending = false;            // AH_MISSION_STATUS queued
        bool timesync_pending = false;           // TIMESYNC reply queued (answers ts1 below)
        int64_t timesync_ts1 = 0;
        bool timesync_seen = false;              // the peer synchronises its clock to ours (stamps its frames)
        bool serial_pending = false;             // SERIAL_CONTROL reply queued
        uint8_t serial_n = 0;
        uint8_t serial_data[70] = {};
        bool hb_sent = false;
        uint32_t hb_last_us = 0;
        // no stream falls due before wake_us (service_tx skips the pass when nothing is
        // queued either); recomputed after each full pass, forgotten on any change
        uint32_t wake_us = 0;
        bool wake_known = false;
        // receive resynchronisation: the bytes of the frame being parsed, re-scanned
        // from the byte after its start when its CRC fails (the generated parser alone
        // would lose good frames a false start byte swallowed)
        uint8_t window[MAVLINK_MAX_PACKET_LEN] = {};
        uint16_t window_n = 0;
        uint8_t rescan[MAVLINK_MAX_PACKET_LEN] = {};
        uint16_t rescan_head = 0, rescan_n = 0;  // pending bytes: rescan[head, n)
        mavlink_signing_t signing = {};
        bool signing_on = false;
        LinkCounters c;
        MsgTally tally[kMaxTally] = {};
        int tally_n = 0;
        GcsLinkState g;                          // ground-station services (gcs_*.cpp)
    };

    void configure_rates(Link &l);
    void configure_line(Link &l);  // the serial line rate of a radio / companion link
    void configure_signing(Link &l);
    void poll_rx(Link &l, uint32_t now_us);
    void rx_byte(Link &l, uint8_t b, uint32_t now_us);
    void requeue_window(Link &l);
    void handle(Link &l, const mavlink_message_t &msg, uint32_t now_us);
    void handle_command(Link &l, const mavlink_message_t &msg, uint32_t now_us);
    void handle_param_set(Link &l, const mavlink_message_t &msg);
    void param_changed(int idx);  // save, reconfigure what depends on it, announce
    void handle_hil_sensor(Link &l, const mavlink_message_t &msg);
    uint8_t try_arm(char *why, size_t why_n, bool force);
    uint8_t preflight_calibration(Link &l, const mavlink_command_long_t &c);
    void run_failsafe(uint32_t now_us);
    void report_failsafe(const FailsafeResult &r);  // STATUSTEXT per transition (node_failsafe.cpp)
    FenceConfig fence_config() const;
    void set_armed(bool armed, const char *why);
    void queue_ack(Link &l, uint16_t command, uint8_t result, const mavlink_message_t &req);
    void queue_text(Link &l, uint8_t severity, const char *text);
    void service_tx(Link &l, uint32_t now_us);
    void service_tx_pass(Link &l, uint32_t now_us);
    bool tx_queued(const Link &l) const;               // a reply or event waits (outside the schedule)
    uint32_t next_wake(const Link &l, uint32_t now_us) const;  // when the next stream falls due
    void schedule_changed();  // a rate, due time or the origin changed: every link re-reads its schedule
    // A frame of at most this payload (MAVLINK_MSG_ID_*_LEN, the message's full length)
    // fits the link's transmit space and budget now.
    bool fits(Link &l, uint32_t max_payload, bool reserve_heartbeat) const;
    bool emit(Link &l, mavlink_message_t &msg);
    bool pack_stream(Link &l, Stream s, mavlink_message_t &msg, uint32_t now_us);
    void tally(Link &l, uint32_t msgid, uint32_t bytes);
    bool target_is_us(uint8_t target_system) const { return target_system == 0 || target_system == sysid_; }
    // ground-station services, one file each: gcs_identity.cpp, gcs_modes.cpp, gcs_link.cpp
    void gcs_handle(Link &l, const mavlink_message_t &msg, uint32_t now_us);
    void handle_command_int(Link &l, const mavlink_message_t &msg, uint32_t now_us);
    uint8_t gcs_command(Link &l, const mavlink_command_long_t &c);
    bool gcs_request_message(Link &l, uint32_t id, float param2);
    void gcs_service_tx(Link &l, bool limited);
    void gcs_update(uint32_t now_us);
    bool identity_tx(Link &l, bool limited);
    bool modes_tx(Link &l, bool limited);
    uint8_t set_mode_checked(Link &l, uint8_t mode);
    bool ardupilot_modes(const Link &l) const;               // custom_mode numbering of this link
    uint32_t mode_wire(const Link &l, uint8_t mode) const;   // AH_MODE -> this link's custom_mode
    int mode_from_wire(Link &l, double custom, double sub, bool pair);  // -> AH_MODE or -1
    void ardupilot_client(Link &l, bool restart_params);
    uint8_t mission_start(Link &l);  // MAV_CMD_MISSION_START, or a mode change to MISSION
    void modes_note_ftp(Link &l, const uint8_t payload[251]);
    uint8_t takeoff(Link &l, float alt);
    void rtl_choose_point(const double pos[3]);             // gcs_modes.cpp: home or the nearest rally point
    void command_setpoint(const double enu[3]);
    bool gcs_request_modes(Link &l, uint32_t id, float param2);
    uint8_t mode_command(Link &l, const mavlink_command_long_t &c, bool *handled);
    void modes_update();
    float param_wire(const Link &l, int idx) const;
    void param_client_encoding(Link &l, int idx, float wire, uint8_t wire_type);
    // standard mission protocol (gcs_mission.cpp)
    bool mission_handle(Link &l, const mavlink_message_t &msg);
    bool mission_tx(Link &l, bool limited);
    void mission_update();
    uint8_t mission_check_item(const MissionItem &it, uint8_t type, bool float_x_nan, bool float_y_nan) const;
    void mission_reply_ack(Link &l, uint8_t result, uint8_t type, const mavlink_message_t &to);
    void mission_item_in(Link &l, const mavlink_message_t &msg, const MissionItem &it, uint16_t seq, uint8_t type,
                         bool x_nan, bool y_nan);
    // global frame and the telemetry ground stations expect (gcs_global.cpp)
    uint8_t global_interval(Link &l, uint32_t id, float interval_us);
    bool global_handle(Link &l, const mavlink_message_t &msg);
    uint8_t global_command(Link &l, const mavlink_command_long_t &c, bool *handled);
    bool global_request(Link &l, uint32_t id);
    bool global_tx(Link &l, bool limited);
    void global_streams_tx(Link &l, uint32_t now_us, bool limited);
    // the soonest due time of global_streams_tx's streams as an offset from now, if below *min_dt
    void global_streams_wake(const Link &l, uint32_t now_us, int32_t *min_dt) const;
    void global_load_origin();
    uint8_t reposition(Link &l, int32_t lat_e7, int32_t lon_e7, bool has_xy, float z, uint8_t frame);

    Params params_;
    uint32_t params_gen_ = 0;
    Storage *storage_ = nullptr;
    NodeConfig cfg_;
    Link links_[kMaxLinks];
    int n_links_ = 0;
    mavlink_signing_streams_t streams_ = {};  // shared by all links (MAVLink signing spec)
    CommandOutputs out_;
    MissionStatus mission_status_;            // last reported by the application
    const VehicleInputs *in_ = nullptr;       // valid during update()
    FailsafeState fs_;
    FailsafeConfig fs_cfg_;     // from the parameters of generation fs_cfg_gen_ (run_failsafe)
    FenceConfig fence_cfg_;
    uint32_t fs_cfg_gen_ = 0;   // 0: not read yet (init makes the generation >= 1)
    bool fs_land_latched_ = false;
    uint32_t land_ground_since_us_ = 0;
    bool land_on_ground_ = false;
    bool gcs_seen_ = false;
    uint32_t gcs_last_us_ = 0;
    bool cam_seen_ = false;        // a VISION_POSITION_ESTIMATE arrived at least once
    uint32_t cam_last_us_ = 0;
    double home_[3] = {0, 0, 0};   // estimator position at arming (ENU): the geofence's centre
    uint32_t now_us_ = 0;
    uint32_t boot_us_ = 0;
    uint32_t ts_saved_us_ = 0;
    uint8_t sysid_ = 1;
    uint8_t compid_ = 1;  // MAV_COMP_ID_AUTOPILOT1
    RxObserver rx_observer_ = nullptr;
    void *rx_observer_ctx_ = nullptr;
    GcsState gcs_;
    MissionStore mstore_;
    GlobalOrigin origin_;
};

}  // namespace ah::mav
