// lockstep_api.cpp — the compiled lockstep stepper (see lockstep_api.h): the Python
// Sitl.step of aerohook.sim.sitl, one step after another in C++, operation for
// operation in the same order and the same floating-point expressions, so a span of
// K steps leaves the firmware, the chip models and the world where K Python steps
// would have left them.
#include "lockstep_api.h"

#include "instance_api.h"

#include <chrono>
#include <cmath>
#include <cstring>

#include "aerohook/ah_actuators.h"
#include "aerohook/ah_sensors.h"
#include "aerohook/ah_world.h"
#include "mavlink/mav.h"
#include "../hal/sim_hal.h"
#include "../chips/sim_fast_baro.h"
#include "../chips/sim_fast_chips.h"
#include "../chips/sim_fast_esc.h"
#include "../chips/sim_fast_xh430.h"
#include "app_api.h"
#include "sensors_api.h"
#include "lockstep_pallet.h"

namespace {

using ah::lockstep::pallet_frame;
using ah::lockstep::pallet_visible;
using ah::lockstep::sender;
using ah::lockstep::world_to_body;

constexpr double kP0Pa = 101325.0;
constexpr int kLinkUsb = 0, kLinkCompanion = 1;
constexpr uint32_t kAdvanceFirstUs = 100;  // the pass runs at the start of the period

// a normal deviate buffer the caller filled (the Sitl's seeded generator)
struct Noise {
    const double *z;
    size_t n, i;
    // three deviates times sigma (step() checked that a whole step's worth is there)
    void take3(double sigma, double out[3])
    {
        out[0] = sigma * z[i];
        out[1] = sigma * z[i + 1];
        out[2] = sigma * z[i + 2];
        i += 3;
    }
};

// unit quaternion of a rotation vector (series near zero)
void rotvec_to_quat(const double v[3], double q[4])
{
    const double th = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double k = th <= 1e-3 ? 0.5 - th * th / 48.0 + std::pow(th, 4.0) / 3840.0 : std::sin(0.5 * th) / th;
    q[0] = std::cos(0.5 * th);
    q[1] = k * v[0];
    q[2] = k * v[1];
    q[3] = k * v[2];
}

// Hamilton product a b
void quat_mul(const double a[4], const double b[4], double o[4])
{
    o[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    o[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    o[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    o[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
}

// ENU position and FLU->ENU quaternion -> NED position and ZYX Euler angles of FRD->NED
void camera_pose_ned(const double p[3], const double q[4], float ned[3], float rpy[3])
{
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    const double n2 = w * w + x * x + y * y + z * z;
    const double r00 = 1.0 - 2.0 * (y * y + z * z) / n2;
    const double r10 = 2.0 * (x * y + z * w) / n2;
    const double r20 = 2.0 * (x * z - y * w) / n2, r21 = 2.0 * (y * z + x * w) / n2;
    const double r22 = 1.0 - 2.0 * (x * x + y * y) / n2;
    ned[0] = static_cast<float>(p[1]);
    ned[1] = static_cast<float>(p[0]);
    ned[2] = static_cast<float>(-p[2]);
    rpy[0] = static_cast<float>(std::atan2(r21, r22));
    rpy[1] = static_cast<float>(std::asin(r20 < -1.0 ? -1.0 : r20 > 1.0 ? 1.0 : r20));
    rpy[2] = static_cast<float>(std::atan2(r00, r10));
}

bool feed(int link, const mavlink_message_t &m)
{
    uint8_t buf[MAVLINK_MAX_PACKET_LEN];
    const uint16_t n = mavlink_msg_to_send_buffer(buf, &m);
    return ah_app_link_feed(link, buf, n) == n;
}

class Span {
public:
    Span(const ah_lockstep_config_t &c, ah_lockstep_state_t &st, ah_lockstep_span_t &sp)
        : c_(c), st_(st), sp_(sp), w_(static_cast<ah_world_t *>(sp.world)),
          tr_(static_cast<ah_world_truth_t *>(sp.truth)), noise_{sp.noise, sp.noise_n, sp.noise_i}
    {
    }

    // one step; AH_LOCKSTEP_OK or why it could not be done (nothing changed for the
    // resumable errors: ENOISE and EFULL are checked before anything moves)
    int step(uint32_t k)
    {
        if (noise_.i + 12 > noise_.n) return AH_LOCKSTEP_ENOISE;
        if (c_.pallet_period_us && sp_.pallet_noise_i + 4 > sp_.pallet_noise_n) return AH_LOCKSTEP_ENOISE;
        if (sp_.tx_cap - sp_.tx_n < 2 * kLinkTxCap || sp_.chunk_cap - sp_.chunk_n < 2) return AH_LOCKSTEP_EFULL;
        while (ev_ < sp_.n_events && sp_.events[ev_].step <= st_.steps) apply(sp_.events[ev_++]);
        mark();
        if (c_.pallet_period_us)
            if (int e = pallet(); e) return e;
        lap(AH_LOCKSTEP_PHASE_LINKS_IN);
        if (int e = chips(); e) return e;
        lap(AH_LOCKSTEP_PHASE_CHIPS);
        if (int e = camera(); e) return e;
        if (st_.late_n)
            if (int e = deliver_late(); e) return e;
        if (int e = heartbeat(); e) return e;
        if (c_.state_source_truth) ah_app_set_external_state(tr_->xi, tr_->nu);
        lap(AH_LOCKSTEP_PHASE_LINKS_IN);
        const uint32_t t0 = ah_sim_time_us();
        ah_app_advance(kAdvanceFirstUs < c_.dt_us ? kAdvanceFirstUs : c_.dt_us);
        lap(AH_LOCKSTEP_PHASE_FIRMWARE);
        if (c_.dxl_silent) {
            drop_dxl_wire();
        } else if (ah_fast_dxl_exchange2(tr_->xi[7], tr_->xi[8], tr_->nu[6], tr_->nu[7], double(st_.t_us) * 1e-6) <
                   0) {
            return AH_LOCKSTEP_EDXL;
        }
        lap(AH_LOCKSTEP_PHASE_SERVOS);
        const uint32_t spent = ah_sim_time_us() - t0;
        if (spent < c_.dt_us) ah_app_advance(c_.dt_us - spent);
        lap(AH_LOCKSTEP_PHASE_FIRMWARE);
        drain(kLinkUsb);
        drain(kLinkCompanion);
        lap(AH_LOCKSTEP_PHASE_LINKS_OUT);
        ah_fast_esc_step(double(st_.t_us) * 1e-6, st_.throttle);
        st_.joint_current[0] = ah_fast_dxl_current(0);
        st_.joint_current[1] = ah_fast_dxl_current(1);
        lap(AH_LOCKSTEP_PHASE_ESC);
        if (int e = world(); e) return e;
        lap(AH_LOCKSTEP_PHASE_WORLD);
        st_.t_us += c_.dt_us;
        ++st_.steps;
        if (sp_.samples) sample(sp_.samples[k]);
        lap(AH_LOCKSTEP_PHASE_SAMPLE);
        return AH_LOCKSTEP_OK;
    }

    size_t noise_index() const { return noise_.i; }
    // the last step's USB bytes may hold a STATUSTEXT (stop_on_text)
    bool text_seen() const { return text_seen_; }

private:
    using Clock = std::chrono::steady_clock;
    void mark()
    {
        if (sp_.timing) t_ = Clock::now();
    }
    // the time since the last mark goes to phase p (the firmware's minus the I2C models it called)
    void lap(int p)
    {
        if (!sp_.timing) return;
        const Clock::time_point now = Clock::now();
        double ns = std::chrono::duration<double, std::nano>(now - t_).count();
        if (p == AH_LOCKSTEP_PHASE_FIRMWARE) {
            const double dev = ah::sim::take_device_time_ns();
            sp_.phase_ns[AH_LOCKSTEP_PHASE_I2C_MODELS] += dev;
            ns -= dev;
        }
        sp_.phase_ns[p] += ns;
        t_ = now;
    }
    Clock::time_point t_{};

    static constexpr size_t kLinkTxCap = 1u << 17;  // a link's tx queue (app_api.cpp MemLink)

    void apply(const ah_lockstep_event_t &e)
    {
        if (e.kind == AH_LOCKSTEP_SETPOINT) ah_app_set_setpoint(e.v, e.v[3]);
        else if (e.kind == AH_LOCKSTEP_JOINT_TARGET) ah_app_set_joint_target(e.v);
    }

    int chips()
    {
        const int frozen = c_.imu_frozen & 3;  // 1 LSM6DSOX, 2 MPU6050, 3 both keep their last sample
        if (frozen != 3) {
            double na[3], ng[3];
            noise_.take3(c_.accel_sigma, na);
            noise_.take3(c_.gyro_sigma, ng);
            const double *sf = tr_->specific_force_B, *om = tr_->omega_B, *ba = c_.accel_bias, *bg = c_.gyro_bias;
            const double f[3] = {sf[0] + na[0] + ba[0], sf[1] + na[1] + ba[1], sf[2] + na[2] + ba[2]};
            const double w[3] = {om[0] + ng[0] + bg[0], om[1] + ng[1] + bg[1], om[2] + ng[2] + bg[2]};
            const int rc = frozen ? ah_fast_chip_set_truth(frozen == 1 ? 1 : 0, f, w, 25.0)  // the live one alone
                                  : ah_fast_imu_set_truth(f[0], f[1], f[2], w[0], w[1], w[2]);
            if (rc) return AH_LOCKSTEP_ECHIPS;
        }
        if (st_.steps % 5 != 0) return AH_LOCKSTEP_OK;  // field and pressure: the chips' output rates are <= 200 Hz
        double m[3];
        world_to_body(tr_->xi + 3, c_.mag_W, m);
        if (c_.hard_iron_on)
            for (int i = 0; i < 3; ++i) m[i] = m[i] + c_.mag_hard_iron[i];
        if (ah_fast_mags_set_field(m[0], m[1], m[2])) return AH_LOCKSTEP_ECHIPS;
        const double p = kP0Pa * std::pow(1.0 - 2.25577e-5 * tr_->xi[2], 5.25588);  // standard atmosphere
        if (ah_fast_baros_set_truth(p, 25.0)) return AH_LOCKSTEP_ECHIPS;
        return AH_LOCKSTEP_OK;
    }

    int camera()
    {
        if (c_.camera_period_us == 0 || st_.t_us < st_.next_cam_us) return AH_LOCKSTEP_OK;
        st_.next_cam_us += c_.camera_period_us;
        double p[3], q[4];
        if (c_.cam_model) {
            if (!camera_through_model(p, q)) return AH_LOCKSTEP_OK;  // the frame is lost
        } else {
            double np[3], rv[3], dq[4];
            noise_.take3(c_.camera_pos_sigma, np);
            for (int i = 0; i < 3; ++i) p[i] = tr_->xi[i] + np[i];
            noise_.take3(c_.camera_att_sigma, rv);  // the truth composed with a small rotation (body side)
            rotvec_to_quat(rv, dq);
            quat_mul(tr_->xi + 3, dq, q);
        }
        ++st_.camera_sent;
        float ned[3], rpy[3], cov[21] = {};
        cov[0] = NAN;  // covariance unknown
        camera_pose_ned(p, q, ned, rpy);
        mavlink_status_t s = sender(st_.camera_seq);
        mavlink_message_t m;
        mavlink_msg_vision_position_estimate_pack_status(c_.camera_sysid, c_.camera_compid, &s, &m, st_.t_us, ned[0],
                                                         ned[1], ned[2], rpy[0], rpy[1], rpy[2], cov, 0);
        if (c_.camera_latency_us == 0) return feed(kLinkCompanion, m) ? AH_LOCKSTEP_OK : AH_LOCKSTEP_ELINK;
        // stamped at the exposure, delivered late
        if (st_.late_n >= sp_.late_cap || !sp_.late) return AH_LOCKSTEP_ELATE;
        ah_lockstep_late_t &l = sp_.late[(st_.late_head + st_.late_n) % sp_.late_cap];
        l.due_us = st_.t_us + c_.camera_latency_us;
        l.len = mavlink_msg_to_send_buffer(l.data, &m);
        ++st_.late_n;
        return AH_LOCKSTEP_OK;
    }

    // the pallet camera at the start of the step (where a mission's hook acted between
    // steps): a frame at its period when the pallet is in view, then the frames now due
    int pallet()
    {
        if (st_.t_us >= st_.pallet_next_us) {
            st_.pallet_next_us += c_.pallet_period_us;
            double range = 0.0;
            if (!tr_->pallet_carried && pallet_visible(c_, *tr_, &range)) {
                if (st_.pallet_n >= sp_.pallet_late_cap || !sp_.pallet_late) return AH_LOCKSTEP_ELATE;
                ah_lockstep_late_t &l = sp_.pallet_late[(st_.pallet_head + st_.pallet_n) % sp_.pallet_late_cap];
                l.len = pallet_frame(c_, *tr_, range, st_.t_us, st_.camera_seq, sp_.pallet_noise + sp_.pallet_noise_i,
                                     l.data);
                l.due_us = st_.t_us + c_.pallet_latency_us;
                sp_.pallet_noise_i += 4;
                ++st_.pallet_n;
            }
        }
        const int sent = deliver_due(sp_.pallet_late, sp_.pallet_late_cap, st_.pallet_head, st_.pallet_n);
        if (sent < 0) return sent;
        st_.pallet_sent += static_cast<uint32_t>(sent);
        return AH_LOCKSTEP_OK;
    }

    // the camera frames whose latency has passed
    int deliver_late()
    {
        const int sent = deliver_due(sp_.late, sp_.late_cap, st_.late_head, st_.late_n);
        return sent < 0 ? sent : AH_LOCKSTEP_OK;
    }

    // the frames of a latency ring whose time has come, oldest first, into the companion
    // link: how many, or AH_LOCKSTEP_ELINK
    int deliver_due(const ah_lockstep_late_t *ring, uint32_t cap, uint32_t &head, uint32_t &n) const
    {
        int sent = 0;
        while (n) {
            const ah_lockstep_late_t &l = ring[head];
            if (l.due_us > st_.t_us) break;
            if (ah_app_link_feed(kLinkCompanion, l.data, l.len) != l.len) return AH_LOCKSTEP_ELINK;
            head = (head + 1) % cap;
            --n;
            ++sent;
        }
        return sent;
    }

    // the body pose the Pi computes from one frame of the marker camera model (false: frame
    // lost): the camera pose {C} in {W} taken back through the extrinsics,
    // q_WB = q_WC q_BC^-1, p = p_WC - R(q_WB) r_C
    bool camera_through_model(double p[3], double q[4])
    {
        const ah_cam_model_t *m = static_cast<const ah_cam_model_t *>(c_.cam_model);
        double p_WC[3], q_WC[4];
        const int res = ah_sens_camera(m, static_cast<ah_rng_t *>(c_.cam_rng), tr_->xi, tr_->xi + 3, p_WC, q_WC);
        if (res == AH_CAM_DROPPED) {
            ++st_.camera_dropped;
            return false;
        }
        if (res == AH_CAM_FLIPPED) ++st_.camera_flipped;
        const double *qbc = m->camera_q_BC;
        const double q_CB[4] = {qbc[0], -qbc[1], -qbc[2], -qbc[3]};
        quat_mul(q_WC, q_CB, q);
        const double q_inv[4] = {q[0], -q[1], -q[2], -q[3]};
        double lever[3];
        world_to_body(q_inv, m->camera_pos_B, lever);  // R(q) r_C
        for (int i = 0; i < 3; ++i) p[i] = p_WC[i] - lever[i];
        return true;
    }

    // the servos are silent: what the firmware put on the RS485 wire goes nowhere
    static void drop_dxl_wire()
    {
        uint8_t buf[256];
        while (ah_app_dxl_take_wire(buf, sizeof buf) == sizeof buf) {
        }
    }

    int heartbeat()
    {
        if (c_.heartbeat_period_us == 0 || st_.t_us < st_.next_hb_us) return AH_LOCKSTEP_OK;
        st_.next_hb_us += c_.heartbeat_period_us;
        mavlink_status_t s = sender(st_.gcs_seq);
        mavlink_message_t m;
        mavlink_msg_heartbeat_pack_status(c_.gcs_sysid, c_.gcs_compid, &s, &m, MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0,
                                          0, 0);
        return feed(kLinkUsb, m) ? AH_LOCKSTEP_OK : AH_LOCKSTEP_ELINK;
    }

    void drain(int link)
    {
        size_t n = ah_app_link_take_tx(link, sp_.tx + sp_.tx_n, sp_.tx_cap - sp_.tx_n);
        if (n == 0) return;
        if (link == kLinkUsb && c_.stop_on_text && may_hold_text(sp_.tx + sp_.tx_n, n)) text_seen_ = true;
        if (c_.tx_keep_n > 0) {
            if (link != kLinkUsb) return;
            if (!st_.tx_unfiltered) n = keep_frames(sp_.tx + sp_.tx_n, n);
            if (n == 0) return;
        }
        ah_lockstep_chunk_t &ch = sp_.chunks[sp_.chunk_n++];
        ch.t_us = st_.t_us;
        ch.link = link;
        ch.offset = static_cast<uint32_t>(sp_.tx_n);
        ch.len = static_cast<uint32_t>(n);
        sp_.tx_n += n;
    }

    bool wanted(uint32_t id) const
    {
        for (int32_t j = 0; j < c_.tx_keep_n && j < 8; ++j)
            if (c_.tx_keep_ids[j] == id) return true;
        return false;
    }

    // the wanted whole MAVLink 2 frames of b, moved to its front; from a byte that starts no
    // frame or a frame cut at the end on, everything is kept (and from then on, every step)
    size_t keep_frames(uint8_t *b, size_t n)
    {
        size_t i = 0, o = 0;
        while (i < n) {
            const size_t size = b[i] == MAVLINK_STX && i + 9 < n
                                    ? MAVLINK_NUM_NON_PAYLOAD_BYTES + b[i + 1] +
                                          ((b[i + 2] & MAVLINK_IFLAG_SIGNED) ? MAVLINK_SIGNATURE_BLOCK_LEN : 0)
                                    : 0;
            if (size == 0 || i + size > n) {
                st_.tx_unfiltered = 1;
                std::memmove(b + o, b + i, n - i);
                return o + (n - i);
            }
            if (wanted(uint32_t(b[i + 7]) | uint32_t(b[i + 8]) << 8 | uint32_t(b[i + 9]) << 16)) {
                std::memmove(b + o, b + i, size);
                o += size;
            }
            i += size;
        }
        return o;
    }

    // true when b may hold a STATUSTEXT (253). The frames are walked by their lengths from
    // the start; where that fails (b does not start at a frame) every 0xFD / 0xFE byte from
    // there on is taken as a v2 / v1 start, and a start too near the end to show its id
    // counts, so a real one is never missed (a false one only ends the span early)
    static bool may_hold_text(const uint8_t *b, size_t n)
    {
        size_t i = 0;
        while (i < n) {  // whole frames
            if (b[i] == MAVLINK_STX) {
                if (i + 9 >= n) return true;
                if (b[i + 7] == MAVLINK_MSG_ID_STATUSTEXT && b[i + 8] == 0 && b[i + 9] == 0) return true;
                i += MAVLINK_NUM_NON_PAYLOAD_BYTES + b[i + 1] + ((b[i + 2] & MAVLINK_IFLAG_SIGNED) ? 13 : 0);
            } else if (b[i] == MAVLINK_STX_MAVLINK1) {
                if (i + 5 >= n) return true;
                if (b[i + 5] == MAVLINK_MSG_ID_STATUSTEXT) return true;
                i += 8 + b[i + 1];
            } else {
                break;
            }
        }
        for (; i < n; ++i) {  // not at a frame: any start byte
            if (b[i] == MAVLINK_STX) {
                if (i + 9 >= n || (b[i + 7] == MAVLINK_MSG_ID_STATUSTEXT && b[i + 8] == 0 && b[i + 9] == 0))
                    return true;
            } else if (b[i] == MAVLINK_STX_MAVLINK1) {
                if (i + 5 >= n || b[i + 5] == MAVLINK_MSG_ID_STATUSTEXT) return true;
            }
        }
        return false;
    }

    int world()
    {
        ah_plant_input_t in;
        std::memset(&in, 0, sizeof in);
        for (int i = 0; i < 4; ++i) {
            const double u = st_.throttle[i];
            if (!std::isfinite(u) || u < 0.0 || u > AH_THROTTLE_MAX) return AH_LOCKSTEP_EWORLD;
            in.throttle[i] = u;
        }
        for (int j = 0; j < 2; ++j) {
            if (!std::isfinite(st_.joint_current[j])) return AH_LOCKSTEP_EWORLD;
            in.joint_cmd[j] = st_.joint_current[j];
        }
        in.battery_v = c_.battery_v;
        const int s = ah_world_step_cached(w_, static_cast<ah_world_cache_t *>(sp_.world_cache), &in,
                                           double(c_.dt_us) * 1e-6, tr_);
        if (s < 0) {
            sp_.world_status = s;
            return AH_LOCKSTEP_EWORLD;
        }
        tr_->pallet_event = w_->last_event;
        return AH_LOCKSTEP_OK;
    }

    void sample(ah_lockstep_sample_t &o)
    {
        std::memcpy(o.xi, tr_->xi, sizeof o.xi);
        std::memcpy(o.nu, tr_->nu, sizeof o.nu);
        ah_app_diag(&diag_);
        std::memcpy(o.est_xi, diag_.xi, sizeof o.est_xi);
        std::memcpy(o.q_des, diag_.q_des, sizeof o.q_des);
        std::memcpy(o.joint_ref, diag_.joint_ref, sizeof o.joint_ref);
        o.armed = diag_.armed;
        o.failsafe = diag_.failsafe;
        o.fs_action = diag_.fs_action;
        int contact = tr_->hook_contact;
        for (int i = 0; i < AH_WORLD_NFEET; ++i) contact |= tr_->foot_contact[i];
        o.contact = contact != 0;
        o.pallet_contact = tr_->pallet_contact;
        o.pallet_carried = tr_->pallet_carried;
        o.pallet_z = tr_->pallet_pos_W[2];
    }

    const ah_lockstep_config_t &c_;
    ah_lockstep_state_t &st_;
    ah_lockstep_span_t &sp_;
    ah_world_t *w_;
    ah_world_truth_t *tr_;
    Noise noise_;
    size_t ev_ = 0;
    bool text_seen_ = false;
    ah_app_diag_t diag_;
};

// the steps of one call; kept out of line so that a profiler can count a span on its own
// (valgrind --tool=callgrind --toggle-collect='*run_span*')
__attribute__((noinline)) uint32_t run_span(const ah_lockstep_config_t &cfg, ah_lockstep_state_t &st,
                                            ah_lockstep_span_t &span, uint32_t steps)
{
    Span s(cfg, st, span);
    uint32_t k = 0;
    for (; k < steps; ++k) {
        const int e = s.step(k);
        if (e != AH_LOCKSTEP_OK) {
            span.error = e;
            break;
        }
        if (s.text_seen()) {
            span.stopped = 1;
            ++k;
            break;
        }
    }
    span.noise_i = s.noise_index();
    return k;
}

}  // namespace

extern "C" {

uint32_t ah_lockstep_run(struct ah_sim_instance *h, const ah_lockstep_config_t *cfg, ah_lockstep_state_t *st,
                         ah_lockstep_span_t *span, uint32_t steps)
{
    if (!cfg || !st || !span || !span->world || !span->truth || !span->tx || !span->chunks || cfg->dt_us == 0 ||
        span->tx_n > span->tx_cap || span->chunk_n > span->chunk_cap || span->noise_i > span->noise_n ||
        (cfg->cam_model && !cfg->cam_rng) || (st->late_n && (st->late_n > span->late_cap || !span->late ||
                                                            st->late_head >= span->late_cap)) ||
        (span->noise_n && !span->noise) || (span->n_events && !span->events) || ah_fast_dxl_count() < 0 ||
        (cfg->pallet_period_us && (!span->pallet_late || !span->pallet_late_cap || st->pallet_n > span->pallet_late_cap ||
                                   st->pallet_head >= span->pallet_late_cap || span->pallet_noise_i > span->pallet_noise_n ||
                                   (span->pallet_noise_n && !span->pallet_noise)))) {
        if (span) span->error = AH_LOCKSTEP_EARG;
        return 0;
    }
    ah_sim_instance_t *const prev = ah_sim_instance_select(h);
    span->error = AH_LOCKSTEP_OK;
    span->stopped = 0;
    ah::sim::set_device_timing(span->timing != 0);
    ah::sim::take_device_time_ns();
    const uint32_t k = run_span(*cfg, *st, *span, steps);
    ah::sim::set_device_timing(false);
    ah_sim_instance_select(prev);
    return k;
}

}  // extern "C"
