/* ah_world_setup.c — setting up a world (see ah_world.h): parameter checks, the
 * vehicle model with and without a rigidly held pallet, the state and the pallet's
 * resting place. The step (contact, rope and wind forces, RK4, pallet events) is
 * ah_world.c. */
#include "aerohook/ah_world.h"

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"
#include "ah_world_internal.h"

#include <math.h>

static int finite3(const double v[3]) { return ah_all_finite(v, 3); }

int ah_world_params_check(const ah_world_params_t *wp)
{
    int st, i;
    if (!wp) return AH_ERR_ARG;
    if (!isfinite(wp->ground_z) || !ah_all_finite(wp->feet_B, AH_WORLD_NFEET * 3)) return AH_ERR_NONFINITE;
    st = ah_contact_params_check(&wp->gear);
    if (st != AH_OK) return st;
    st = ah_contact_params_check(&wp->hook);
    if (st != AH_OK) return st;
    if (!finite3(wp->wind_mean_W) || !finite3(wp->gust_amp_W) || !isfinite(wp->gust_start) ||
        !isfinite(wp->gust_duration) || !finite3(wp->turb_sigma) || !finite3(wp->turb_length) ||
        !isfinite(wp->turb_airspeed_min))
        return AH_ERR_NONFINITE;
    for (i = 0; i < 3; ++i)
        if (wp->turb_sigma[i] < 0.0 || !(wp->turb_length[i] > 0.0)) return AH_ERR_RANGE;
    if (!(wp->turb_airspeed_min > 0.0)) return AH_ERR_RANGE;
    if (wp->pallet_enabled) {
        st = ah_contact_params_check(&wp->pallet_ground);
        if (st != AH_OK) return st;
        st = ah_contact_params_check(&wp->pallet_body);
        if (st != AH_OK) return st;
        if (!isfinite(wp->pallet_mass) || !finite3(wp->pallet_size) || !isfinite(wp->loop_width) ||
            !isfinite(wp->loop_height) || !isfinite(wp->loop_depth) || !isfinite(wp->catch_speed))
            return AH_ERR_NONFINITE;
        if (!(wp->pallet_mass > 0.0) || !(wp->pallet_size[0] > 0.0) || !(wp->pallet_size[1] > 0.0) ||
            !(wp->pallet_size[2] > 0.0) || !(wp->loop_width > 0.0) || !(wp->loop_height > 0.0) ||
            !(wp->loop_depth > 0.0) || wp->catch_speed < 0.0)
            return AH_ERR_RANGE;
        if (wp->pallet_pendulum) {
            if (!isfinite(wp->rope_stiffness) || !isfinite(wp->rope_damping)) return AH_ERR_NONFINITE;
            if (!(wp->rope_stiffness > 0.0) || wp->rope_damping < 0.0) return AH_ERR_RANGE;
        }
    }
    return AH_OK;
}

/* link 2 carrying a point mass at the hook: mass, first moment and the inertia
 * about the {L2} origin grow by m, m h and m (|h|^2 I - h h^T) (parallel axes). */
static void load_model(ah_dyn_model_t *m, double mass)
{
    const double *h = m->hook_p;
    double hh = ah_v3_dot(h, h);
    int r, c;
    m->mass[2] += mass;
    for (r = 0; r < 3; ++r) m->mcom[6 + r] += mass * h[r];
    for (r = 0; r < 3; ++r)
        for (c = 0; c < 3; ++c) m->inertia_o[18 + 3 * r + c] += mass * ((r == c ? hh : 0.0) - h[r] * h[c]);
}

int ah_world_init(ah_world_t *w, const ah_vehicle_t *p, const ah_plant_config_t *cfg,
                  const ah_world_params_t *wp, uint64_t seed)
{
    static const double zero3[3] = {0.0, 0.0, 0.0};
    static const double zero2[2] = {0.0, 0.0};
    int st, i;
    if (!w || !p || !cfg || !wp) return AH_ERR_ARG;
    st = ah_vehicle_check(p);
    if (st != AH_OK) return st;
    st = ah_world_params_check(wp);
    if (st != AH_OK) return st;
    w->vehicle = *p;
    w->wp = *wp;
    w->plant_cfg = *cfg;
    w->plant_cfg.hook_force = 1;
    st = ah_dyn_model_from_vehicle(&w->vehicle, &w->model_free);
    if (st != AH_OK) return st;
    w->model_loaded = w->model_free;
    if (wp->pallet_enabled && !wp->pallet_pendulum) load_model(&w->model_loaded, wp->pallet_mass);
    ah_plant_state_init(&w->plant, zero3, zero2, 0.0);
    for (i = 0; i < AH_WORLD_NFEET; ++i) ah_contact_state_init(&w->feet[i]);
    ah_contact_state_init(&w->hook);
    for (i = 0; i < 3; ++i) w->turb_W[i] = 0.0;
    ah_rng_seed(&w->rng, seed);
    w->last_event = AH_PALLET_NONE;
    w->n_catches = w->n_releases = 0;
    return ah_world_set_pallet(w, zero3, 0.0);
}

int ah_world_set_state(ah_world_t *w, const ah_plant_state_t *s)
{
    int i;
    double q[4];
    if (!w || !s) return AH_ERR_ARG;
    if (!ah_all_finite(s->xi, AH_NQ) || !ah_all_finite(s->nu, AH_NV) ||
        !ah_all_finite(s->rotor_w, AH_NUM_ROTORS) || !isfinite(s->t))
        return AH_ERR_NONFINITE;
    for (i = 0; i < 4; ++i) q[i] = s->xi[3 + i];
    if (ah_quat_normalize(q) != AH_OK) return AH_ERR_SINGULAR;
    w->plant = *s;
    for (i = 0; i < 4; ++i) w->plant.xi[3 + i] = q[i];
    for (i = 0; i < AH_WORLD_NFEET; ++i) ah_contact_state_init(&w->feet[i]);
    ah_contact_state_init(&w->hook);
    for (i = 0; i < AH_WORLD_NFEET; ++i) ah_contact_box_state_init(&w->pallet_feet[i]);
    ah_contact_box_state_init(&w->pallet_hook);
    w->pallet.hook_prev_valid = 0;
    return AH_OK;
}

/* The resting pallet's cuboid where it now stands, no point touching it yet. */
void ah_world_rest_pallet_box(ah_world_t *w)
{
    int i;
    if (!w->wp.pallet_enabled ||
        ah_contact_box_set(&w->pallet_box, w->pallet.pos_W, w->pallet.yaw, w->wp.pallet_size) != AH_OK) {
        static const ah_contact_box_t none = {{0.0, 0.0, 0.0}, 1.0, 0.0, {0.0, 0.0, 0.0}}; /* touches nothing */
        w->pallet_box = none;
    }
    for (i = 0; i < AH_WORLD_NFEET; ++i) ah_contact_box_state_init(&w->pallet_feet[i]);
    ah_contact_box_state_init(&w->pallet_hook);
}

int ah_world_set_pallet(ah_world_t *w, const double pos_W[3], double yaw)
{
    int i;
    if (!w || !pos_W) return AH_ERR_ARG;
    if (!finite3(pos_W) || !isfinite(yaw)) return AH_ERR_NONFINITE;
    w->pallet.carried = 0;
    for (i = 0; i < 3; ++i) {
        w->pallet.pos_W[i] = pos_W[i];
        w->pallet.vel_W[i] = 0.0;
        w->pallet.offset_W[i] = 0.0;
    }
    w->pallet.pos_W[2] = w->wp.ground_z;
    w->pallet.yaw = yaw;
    w->pallet.hook_prev_z_P = 0.0;
    w->pallet.hook_prev_valid = 0;
    w->pallet.rope_length = 0.0;
    ah_contact_state_init(&w->pallet.ground);
    ah_world_rest_pallet_box(w);
    return AH_OK;
}
