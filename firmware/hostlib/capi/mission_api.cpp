// mission_api.cpp — extern "C" surface of the pick-and-place mission
// (firmware/src/mission/) for Python (host/aerohook/fw/mission.py). The description is
// the mission's C struct itself; the other structs are plain C mirrors of the C++ ones
// (declared in mission_api.h; layouts pinned by static_asserts and field copies, so the
// C++ side may grow without silently breaking cffi); the Mission lives in caller memory.
#include "mission_api.h"

#include <cstddef>
#include <cstdint>
#include <new>

#include "mission/mission.h"

using namespace ah::mission;

namespace {

static_assert(sizeof(ahmis_config_t) == sizeof(double) * 20, "ahmis_config_t mirrors Config");
static_assert(sizeof(Description) == sizeof(ahmis_description_t), "Description adds defaults, no fields");

Mission *ctx(void *p) { return static_cast<Mission *>(p); }

Description to_cpp(const ahmis_description_t &c)
{
    Description d;
    static_cast<ahmis_description_t &>(d) = c;  // Description is the C struct with its defaults
    return d;
}

// Config is all doubles in the order of ahmis_config_t
#define AHMIS_CONFIG_FIELDS(X)                                                                                    \
    X(tol_pos) X(tol_vel) X(fine_pos) X(fine_vel) X(fine_dwell) X(carry_dwell) X(hook_dwell) X(joint_tol)         \
    X(timeout_margin) X(catch_wait) X(hold_s) X(land_speed) X(link_timeout) X(load_tau) X(load_fraction)          \
    X(landed_vz) X(landed_time) X(gravity) X(clear_radius) X(clear_climb)

Input to_cpp(const ahmis_input_t &c)
{
    Input in;
    in.now_us = c.now_us;
    for (int j = 0; j < 3; ++j) {
        in.pos[j] = c.pos[j];
        in.vel[j] = c.vel[j];
    }
    in.joints[0] = c.joints[0];
    in.joints[1] = c.joints[1];
    in.est_ok = c.est_ok != 0;
    in.link_ok = c.link_ok != 0;
    in.thrust_z = c.thrust_z;
    in.accel_z = c.accel_z;
    in.load_flag = c.load_flag;
    return in;
}

void to_c(const Output &o, ahmis_output_t *c)
{
    for (int j = 0; j < 3; ++j) {
        c->pos[j] = o.pos[j];
        c->vel[j] = o.vel[j];
    }
    c->yaw = o.yaw;
    c->joints[0] = o.joints[0];
    c->joints[1] = o.joints[1];
    c->phase = static_cast<int>(o.phase);
    c->abort_cause = static_cast<int>(o.abort);
    c->armed = o.armed ? 1 : 0;
    c->loaded = o.loaded ? 1 : 0;
    c->success = o.success ? 1 : 0;
    c->load_mass = o.load_mass;
}

}  // namespace

extern "C" {

size_t ahmis_size(void) { return sizeof(Mission); }

void ahmis_default_description(ahmis_description_t *out) { *out = Description(); }

void ahmis_default_config(ahmis_config_t *out)
{
    const Config c;
#define AHMIS_COPY_OUT(f) out->f = c.f;
    AHMIS_CONFIG_FIELDS(AHMIS_COPY_OUT)
#undef AHMIS_COPY_OUT
}

void ahmis_init(void *mem, const ahmis_config_t *cfg)
{
    Config c;
#define AHMIS_COPY_IN(f) c.f = cfg->f;
    AHMIS_CONFIG_FIELDS(AHMIS_COPY_IN)
#undef AHMIS_COPY_IN
    new (mem) Mission(c);
}

int ahmis_valid(const ahmis_description_t *d) { return Mission::valid(to_cpp(*d)) ? 1 : 0; }

// 0 ok, 1 busy, 2 bad description, 3 not ready (estimate invalid or link down)
int ahmis_start(void *mem, const ahmis_description_t *d, const ahmis_input_t *in)
{
    return static_cast<int>(ctx(mem)->start(to_cpp(*d), to_cpp(*in)));
}

void ahmis_abort(void *mem) { ctx(mem)->abort_command(); }

void ahmis_step(void *mem, const ahmis_input_t *in, ahmis_output_t *out) { to_c(ctx(mem)->step(to_cpp(*in)), out); }

void ahmis_output(const void *mem, ahmis_output_t *out) { to_c(static_cast<const Mission *>(mem)->output(), out); }

const char *ahmis_phase_name(int p) { return phase_name(static_cast<Phase>(p)); }
const char *ahmis_abort_name(int a) { return abort_name(static_cast<Abort>(a)); }

}  // extern "C"
