// mavlink_api.cpp — see mavlink_api.h. Links are byte buffers: the test feeds the
// receive side and takes what the node transmitted; a link's tx_space models a
// transmit buffer that empties when the test takes the bytes.
#include "mavlink_api.h"

#include <cstring>
#include <new>

#include "mavlink/failsafe.h"
#include "mavlink/node.h"
#include "../hal/sim_mem_io.h"

using namespace ah;

namespace {

using MemLink = hostlib::MemLink<1 << 16, 1 << 17>;  // sim_mem_io.h
using MemStorage = hostlib::MemStorage<1080>;

struct Ctx {
    MemStorage storage;
    MemLink links[mav::Node::kMaxLinks];
    int kinds[mav::Node::kMaxLinks] = {};
    int n_links = 0;
    mav::Node node;
    mav::VehicleInputs in;
};

Ctx *ctx(void *p) { return static_cast<Ctx *>(p); }
const Ctx *cctx(const void *p) { return static_cast<const Ctx *>(p); }

int boot(Ctx *c, uint32_t now_us)
{
    const int r = static_cast<int>(c->node.init(&c->storage, mav::NodeConfig(), now_us));
    for (int k = 0; k < c->n_links; ++k) {
        const mav::LinkKind kind = c->kinds[k] == 0 ? mav::LinkKind::Radio
                                   : c->kinds[k] == 1 ? mav::LinkKind::Usb
                                                      : mav::LinkKind::Companion;
        c->node.add_link(&c->links[k], kind, static_cast<uint8_t>(k), now_us);
    }
    return r;
}

}  // namespace

extern "C" {

size_t ah_mavtest_size(void) { return sizeof(Ctx); }

int ah_mavtest_init(void *p, int n_links, const int *kinds, const uint32_t *tx_space, uint32_t now_us)
{
    if (n_links < 1 || n_links > mav::Node::kMaxLinks) return -1;
    Ctx *c = new (p) Ctx();
    c->n_links = n_links;
    for (int k = 0; k < n_links; ++k) {
        c->kinds[k] = kinds[k];
        c->links[k].limit = tx_space ? tx_space[k] : 0;
    }
    return boot(c, now_us);
}

int ah_mavtest_reboot(void *p, uint32_t now_us) { return boot(ctx(p), now_us); }

void ah_mavtest_set_inputs(void *p, const ah_mavtest_inputs_t *s)
{
    mav::VehicleInputs &in = ctx(p)->in;
    in.sensors.present = s->sensors_present;
    in.sensors.enabled = s->sensors_enabled;
    in.sensors.healthy = s->sensors_healthy;
    in.estimator.converged = s->est_converged != 0;
    in.estimator.diverged = s->est_diverged != 0;
    in.estimator.camera_fused = s->camera_fused != 0;
    for (int k = 0; k < 4; ++k) in.estimator.q[k] = s->q[k];
    for (int k = 0; k < 3; ++k) {
        in.estimator.omega[k] = s->omega[k];
        in.estimator.pos[k] = s->pos[k];
        in.estimator.vel[k] = s->vel[k];
        in.estimator.pos_std[k] = s->pos_std[k];
        in.estimator.att_std[k] = s->att_std[k];
        in.imu.accel[k] = s->accel[k];
        in.imu.gyro[k] = s->gyro[k];
        in.imu.mag[k] = s->mag[k];
    }
    in.estimator.innovation_ratio = s->innovation_ratio;
    in.estimator.sustained_ratio = s->innovation_ratio;  // the harness has no frame history: one value for both
    in.battery.valid = s->batt_valid != 0;
    in.battery.voltage_v = static_cast<float>(s->batt_v);
    in.battery.current_a = static_cast<float>(s->batt_a);
    in.battery.remaining_pct = static_cast<int8_t>(s->batt_pct);
    in.imu.temperature_c = s->imu_temp_c;
    in.baro.pressure_hpa = s->pressure_hpa;
    in.baro.temperature_c = s->baro_temp_c;
    for (int k = 0; k < 2; ++k) {
        in.joints.position[k] = s->joint_pos[k];
        in.joints.velocity[k] = s->joint_vel[k];
        in.joints.effort[k] = s->joint_effort[k];
    }
    for (int k = 0; k < 4; ++k) in.esc_pulse_us[k] = s->esc_us[k];
    in.throttle_pct = s->throttle_pct;
    in.airborne = s->airborne != 0;
    in.safety.landed = !in.airborne;  // the node bench has no land detector: the flag stands for both
    in.safety.imu_lost = s->imu_lost != 0;
    in.safety.imu_stuck = s->imu_stuck != 0;
    in.safety.attitude_limit = s->attitude_limit != 0;
    in.safety.servo_lost = s->servo_lost != 0;
}

int ah_mavtest_feed(void *p, int link, const uint8_t *bytes, size_t n)
{
    Ctx *c = ctx(p);
    if (link < 0 || link >= c->n_links) return -1;
    MemLink &l = c->links[link];
    if (n > l.rx_free()) return -1;  // all or nothing
    l.feed(bytes, n);
    return 0;
}

void ah_mavtest_update(void *p, uint32_t now_us) { ctx(p)->node.update(now_us, ctx(p)->in); }

size_t ah_mavtest_take_tx(void *p, int link, uint8_t *out, size_t cap)
{
    Ctx *c = ctx(p);
    if (link < 0 || link >= c->n_links) return 0;
    return c->links[link].take(out, cap);
}

void ah_mavtest_outputs(const void *p, ah_mavtest_outputs_t *o)
{
    const mav::CommandOutputs &s = cctx(p)->node.outputs();
    std::memset(o, 0, sizeof *o);
    o->armed = s.armed;
    o->mode = s.mode;
    o->pilot_mode = s.pilot_mode;
    o->reboot_requested = s.reboot_requested;
    for (int k = 0; k < 2; ++k) {
        o->joint_target[k] = s.joint_target[k];
        o->hil_joint_pos[k] = s.hil.joint_pos[k];
        o->hil_joint_vel[k] = s.hil.joint_vel[k];
        o->hil_joint_effort[k] = s.hil.joint_effort[k];
    }
    o->joint_speed = s.joint_speed;
    o->sp_valid = s.setpoint.valid;
    o->sp_yaw = s.setpoint.yaw;
    o->cam_fresh = s.camera.fresh;
    o->cam_time_us = s.camera.time_us;
    for (int k = 0; k < 3; ++k) {
        o->sp_pos[k] = s.setpoint.pos[k];
        o->sp_vel[k] = s.setpoint.vel[k];
        o->cam_pos[k] = s.camera.pos[k];
        o->cam_pos_var[k] = s.camera.pos_var[k];
        o->hil_accel[k] = s.hil.imu.accel[k];
        o->hil_gyro[k] = s.hil.imu.gyro[k];
        o->hil_mag[k] = s.hil.imu.mag[k];
    }
    for (int k = 0; k < 4; ++k) o->cam_q[k] = s.camera.q[k];
    o->hil_fresh = s.hil.fresh;
    o->hil_joints_fresh = s.hil.joints_fresh;
    o->hil_time_us = s.hil.time_us;
    o->hil_fields = s.hil.fields_updated;
    o->hil_pressure_hpa = s.hil.baro.pressure_hpa;
    o->hil_temp_c = s.hil.imu.temperature_c;
    o->failsafe = cctx(p)->node.failsafe_active();
}

void ah_mavtest_clear_fresh(void *p)
{
    mav::CommandOutputs &s = ctx(p)->node.outputs_mut();
    s.camera.fresh = false;
    s.hil.fresh = false;
    s.hil.joints_fresh = false;
}

void ah_mavtest_counters(const void *p, int link, ah_mavtest_counters_t *o)
{
    const Ctx *c = cctx(p);
    std::memset(o, 0, sizeof *o);
    if (link < 0 || link >= c->n_links) return;
    const mav::LinkCounters &k = c->node.counters(link);
    o->tx_bytes = k.tx_bytes;
    o->tx_frames = k.tx_frames;
    o->tx_overflows = k.tx_overflows;
    o->tx_deferred = k.tx_deferred;
    o->text_dropped = k.text_dropped;
    o->rx_frames = k.rx_frames;
    o->rx_bad_crc = k.rx_bad_crc;
    o->rx_bad_signature = k.rx_bad_signature;
    o->rx_refused = k.rx_refused;
    o->hb_max_gap_us = k.hb_max_gap_us;
    o->budget_bytes_per_s = c->node.budget_bytes_per_s(link);
    o->signing = c->node.signing_enforced(link);
    o->line_baud = c->links[link].line_baud;
}

void ah_mavtest_send_hil(void *p, uint64_t time_usec, const float controls[16])
{
    ctx(p)->node.send_hil_actuator_controls(time_usec, controls);
}

uint8_t *ah_mavtest_storage(void *p, size_t *n)
{
    *n = sizeof ctx(p)->storage.bytes;
    return ctx(p)->storage.bytes;
}

float ah_mavtest_param(const void *p, const char *name)
{
    char id[16] = {};
    for (size_t k = 0; k < sizeof id && name[k] != '\0'; ++k) id[k] = name[k];
    const int idx = mav::Params::find(id);
    if (idx < 0) return -1e30f;
    const mav::Params &pr = cctx(p)->node.params();
    return mav::Params::def(idx).type == 9 ? pr.f(idx) : static_cast<float>(pr.i(idx));
}

int ah_mavtest_failsafe(uint8_t *state, const double cfg[4], const double in[9], uint8_t *raised, uint8_t *cleared)
{
    mav::FailsafeState st;
    st.active = *state;
    mav::FailsafeConfig c;
    c.gcs_hold_us = static_cast<uint32_t>(cfg[0] * 1e6);
    c.gcs_land_us = static_cast<uint32_t>(cfg[1] * 1e6);
    c.batt_low_v = static_cast<float>(cfg[2]);
    c.est_ratio_max = cfg[3];
    mav::FailsafeInputs i;
    i.now_us = static_cast<uint32_t>(in[0]);
    i.gcs_seen = in[1] != 0;
    i.gcs_last_us = static_cast<uint32_t>(in[2]);
    i.armed = in[3] != 0;
    i.airborne = in[4] != 0;
    i.landed = !i.airborne;  // this older surface has no land detector of its own
    i.batt_valid = in[5] != 0;
    i.batt_v = static_cast<float>(in[6]);
    i.est_diverged = in[7] != 0;
    i.est_innovation_ratio = in[8];
    const mav::FailsafeResult r = mav::failsafe_update(st, c, i);
    *state = static_cast<uint8_t>(st.active);
    *raised = static_cast<uint8_t>(r.raised);
    *cleared = static_cast<uint8_t>(r.cleared);
    return static_cast<int>(r.action);
}

int ah_mavtest_failsafe_ext(ah_mavtest_fs_t *f)
{
    mav::FailsafeState st;
    st.active = f->state;
    st.fence_since_us = f->fence_since_us;
    // the fields the C struct names alike: config and times as they are, the flags
    // (int 0/1 there) as bools
#define AHMT_CONFIG(name) c.name = f->name;
#define AHMT_INPUT(name) i.name = f->name;
#define AHMT_FLAG(name) i.name = f->name != 0;
    mav::FailsafeConfig c;
    AHMT_CONFIG(gcs_hold_us) AHMT_CONFIG(gcs_land_us) AHMT_CONFIG(batt_low_v) AHMT_CONFIG(est_ratio_max)
    AHMT_CONFIG(cam_hold_us) AHMT_CONFIG(cam_land_us) AHMT_CONFIG(fence_hold_us)
    mav::FailsafeInputs i;
    AHMT_INPUT(now_us) AHMT_INPUT(gcs_last_us) AHMT_INPUT(batt_v) AHMT_INPUT(cam_last_us)
    i.est_innovation_ratio = f->est_ratio;
    AHMT_FLAG(gcs_seen) AHMT_FLAG(armed) AHMT_FLAG(landed) AHMT_FLAG(batt_valid) AHMT_FLAG(est_diverged)
    AHMT_FLAG(imu_lost) AHMT_FLAG(imu_stuck) AHMT_FLAG(attitude_limit) AHMT_FLAG(cam_seen) AHMT_FLAG(servo_lost)
    AHMT_FLAG(fence_breach)
#undef AHMT_CONFIG
#undef AHMT_INPUT
#undef AHMT_FLAG
    const mav::FailsafeResult r = mav::failsafe_update(st, c, i);
    f->state = st.active;
    f->fence_since_us = st.fence_since_us;
    f->raised = r.raised;
    f->cleared = r.cleared;
    f->arm_safe = r.arm_safe ? 1 : 0;
    f->action = static_cast<int32_t>(r.action);
    return f->action;
}

}  // extern "C"
