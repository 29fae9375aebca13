/* ah_world.c — ground contact, payload pallet and wind around the plant, with an
 * RK4 step that evaluates the contact forces at every stage; see ah_world.h (set-up:
 * ah_world_setup.c). */
#include "aerohook/ah_world.h"

#include "aerohook/ah_actuators.h"
#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"
#include "ah_world_internal.h"
#include "../flight/ah_dyn_lane.h"

#include <math.h>
#include <string.h>

#define AH_WORLD_PI 3.14159265358979323846
/* the world's RK4 state: the plant's, then the pendulum pallet's bottom position and velocity */
#define WORLD_NX (AH_PLANT_NX + 6)

/* The contact, rope and wind forces at one state. */
typedef struct {
    double foot_f_W[AH_WORLD_NFEET * 3], foot_fn[AH_WORLD_NFEET];
    double hook_f_W[3], hook_fn;
    double pallet_p_W[3], pallet_v_W[3], pallet_f_W[3], pallet_fn;
    double rope_f_W[3]; /* rope on the pallet (pendulum) */
    int rope_taut;
    /* the resting pallet's body on the feet and the hook (zero while carried) */
    double foot_box_f_W[AH_WORLD_NFEET * 3], foot_box_fn[AH_WORLD_NFEET];
    double hook_box_f_W[3], hook_box_fn;
    double wind_f_W[3];
} world_forces_t;

static int finite3(const double v[3]) { return ah_all_finite(v, 3); }


/* Wind velocity at time t (mean + gust + the turbulence held over the step). */
static void wind_at(const ah_world_t *w, double t, double out[3])
{
    const ah_world_params_t *wp = &w->wp;
    double g = 0.0;
    int i;
    if (wp->gust_duration > 0.0 && t >= wp->gust_start && t <= wp->gust_start + wp->gust_duration)
        g = 0.5 * (1.0 - cos(2.0 * AH_WORLD_PI * (t - wp->gust_start) / wp->gust_duration));
    for (i = 0; i < 3; ++i) out[i] = wp->wind_mean_W[i] + g * wp->gust_amp_W[i] + w->turb_W[i];
}

/* the pallet rests on the ground: its body is an obstacle */
static int pallet_resting(const ah_world_t *w)
{
    return w->wp.pallet_enabled && !w->pallet.carried;
}

static int pendulum_carried(const ah_world_t *w)
{
    return w->wp.pallet_enabled && w->wp.pallet_pendulum && w->pallet.carried;
}

/* Tension-only rope from the hook to the pallet's CoM: the force on the pallet. */
static void rope_force(const ah_world_t *w, const ah_world_kin_t *k, world_forces_t *f)
{
    double d[3], dv[3], dist, rate, t;
    int j;
    f->rope_taut = 0;
    for (j = 0; j < 3; ++j) f->rope_f_W[j] = 0.0;
    for (j = 0; j < 3; ++j) {
        d[j] = k->hook_W[j] - f->pallet_p_W[j];
        dv[j] = k->hook_v_W[j] - f->pallet_v_W[j];
    }
    d[2] -= 0.5 * w->wp.pallet_size[2]; /* to the CoM, half the height above the bottom */
    dist = ah_v3_norm(d);
    if (!(dist > w->pallet.rope_length)) return;
    f->rope_taut = 1; /* stretched, even while its damper momentarily cancels the pull */
    rate = ah_v3_dot(dv, d) / dist;
    t = w->wp.rope_stiffness * (dist - w->pallet.rope_length) + w->wp.rope_damping * rate;
    if (!(t > 0.0)) return; /* a rope does not push */
    for (j = 0; j < 3; ++j) f->rope_f_W[j] = t * d[j] / dist;
}

/* The forces on every contact point at the kinematics k; pal is the pendulum pallet's
 * [bottom position, velocity] (read only when it hangs on the rope). */
static void eval_forces(const ah_world_t *w, const ah_world_kin_t *k, const double pal[6], const double wind_W[3],
                        world_forces_t *f)
{
    const int resting = pallet_resting(w), pend = pendulum_carried(w);
    int i, j;
    for (i = 0; i < AH_WORLD_NFEET; ++i) {
        f->foot_fn[i] = f->foot_box_fn[i] = 0.0;
        for (j = 0; j < 3; ++j) f->foot_f_W[3 * i + j] = f->foot_box_f_W[3 * i + j] = 0.0;
        if (k->feet_clear) continue;
        f->foot_fn[i] = ah_contact_force(&w->wp.gear, &w->feet[i], w->wp.ground_z, k->foot_W + 3 * i,
                                         k->foot_v_W + 3 * i, f->foot_f_W + 3 * i);
        if (resting)
            f->foot_box_fn[i] = ah_contact_box_force(&w->wp.pallet_body, &w->pallet_feet[i], &w->pallet_box,
                                                     k->foot_W + 3 * i, k->foot_v_W + 3 * i, f->foot_box_f_W + 3 * i);
    }
    f->hook_fn = ah_contact_force(&w->wp.hook, &w->hook, w->wp.ground_z, k->hook_W, k->hook_v_W, f->hook_f_W);
    f->hook_box_fn = 0.0;
    for (j = 0; j < 3; ++j) f->hook_box_f_W[j] = 0.0;
    if (resting)
        f->hook_box_fn = ah_contact_box_force(&w->wp.hook, &w->pallet_hook, &w->pallet_box, k->hook_W, k->hook_v_W,
                                              f->hook_box_f_W);
    f->pallet_fn = 0.0;
    f->rope_taut = 0;
    for (j = 0; j < 3; ++j) {
        f->pallet_f_W[j] = 0.0;
        f->rope_f_W[j] = 0.0;
        if (pend) {
            f->pallet_p_W[j] = pal[j];
            f->pallet_v_W[j] = pal[3 + j];
        } else if (w->pallet.carried) {
            f->pallet_p_W[j] = k->hook_W[j] + w->pallet.offset_W[j];
            f->pallet_v_W[j] = k->hook_v_W[j];
        } else {
            f->pallet_p_W[j] = w->pallet.pos_W[j];
            f->pallet_v_W[j] = 0.0;
        }
    }
    if (w->wp.pallet_enabled && w->pallet.carried)
        f->pallet_fn = ah_contact_force(&w->wp.pallet_ground, &w->pallet.ground, w->wp.ground_z, f->pallet_p_W,
                                        f->pallet_v_W, f->pallet_f_W);
    if (pend) rope_force(w, k, f);
    for (j = 0; j < 3; ++j)
        f->wind_f_W[j] = w->plant_cfg.drag ? w->vehicle.drag_linear[j] * wind_W[j] : 0.0; /* eq 7.1, relative air */
}

/* The plant input with the world's forces added to the caller's, each a force at a
 * point: into f_ext_W and tau_ext_W (about the base's origin), and for the hook, which
 * link 2 carries, also the joint torques J_t^T R^T f (virtual work: f . v_hook with
 * v_hook = v_W + R (omega x r_hook + J_t theta_dot), as ah_hook_jacobian_nu's rows). */
static void world_input(const ah_world_t *w, const ah_plant_input_t *in, const double xi[AH_NQ],
                        const ah_world_kin_t *k, const world_forces_t *f, ah_plant_input_t *out,
                        double tau_joint[AH_NUM_JOINTS])
{
    int pend = pendulum_carried(w);
    double arm[3], t[3], fh[3], fb[3];
    int i, j;
    *out = *in;
    for (i = 0; i < AH_WORLD_NFEET; ++i) {
        double ff[3]; /* ground + resting pallet's body on the foot */
        if (!(f->foot_fn[i] > 0.0) && !(f->foot_box_fn[i] > 0.0)) continue; /* no force on it */
        for (j = 0; j < 3; ++j) {
            arm[j] = k->foot_W[3 * i + j] - xi[j];
            ff[j] = f->foot_f_W[3 * i + j] + f->foot_box_f_W[3 * i + j];
        }
        ah_lane_cross(arm, ff, t);
        for (j = 0; j < 3; ++j) {
            out->f_ext_W[j] += ff[j];
            out->tau_ext_W[j] += t[j];
        }
    }
    for (j = 0; j < 3; ++j) {
        out->f_ext_W[j] += f->wind_f_W[j];
        /* rigid: the ground pushes the pallet, i.e. the hook; pendulum: the rope pulls the hook */
        fh[j] = in->f_hook_W[j] + f->hook_f_W[j] + f->hook_box_f_W[j] + (pend ? -f->rope_f_W[j] : f->pallet_f_W[j]);
        out->f_hook_W[j] = 0.0; /* mapped here */
        arm[j] = k->hook_W[j] - xi[j];
    }
    tau_joint[0] = tau_joint[1] = 0.0;
    if (fh[0] == 0.0 && fh[1] == 0.0 && fh[2] == 0.0) return;
    ah_lane_cross(arm, fh, t);
    for (j = 0; j < 3; ++j) {
        out->f_ext_W[j] += fh[j];
        out->tau_ext_W[j] += t[j];
    }
    ah_lane_tmulv(k->pose.R, fh, fb);
    for (j = 0; j < AH_NUM_JOINTS; ++j)
        tau_joint[j] = k->Jt_hook_L0[j] * fb[0] + k->Jt_hook_L0[2 + j] * fb[1] + k->Jt_hook_L0[4 + j] * fb[2];
}

static const ah_dyn_model_t *active_model(const ah_world_t *w)
{
    return (w->wp.pallet_enabled && w->pallet.carried && !w->wp.pallet_pendulum) ? &w->model_loaded
                                                                                 : &w->model_free;
}

static int rotor_lag_on(const ah_world_t *w) { return w->plant_cfg.rotor_lag && w->vehicle.rotor_lag > 0.0; }

/* x = [xi, nu, rotor_w, pallet p, pallet v] -> x_dot, with every force evaluated at x
 * and the step's held input h of in; kin: the kinematics at x if the caller has them
 * (else NULL); f and ev (may be NULL) get the forces and the plant evaluation behind it */
static int deriv_full(const ah_world_t *w, const ah_plant_input_t *in, const ah_plant_hold_t *h,
                      const double wind_W[3], const double x[WORLD_NX], double xd[WORLD_NX],
                      const ah_world_kin_t *kin, world_forces_t *f, ah_plant_eval_t *ev)
{
    ah_world_kin_t kl;
    world_forces_t fl;
    ah_plant_input_t pin;
    ah_plant_eval_t evl;
    double tau_joint[AH_NUM_JOINTS];
    const double *xi = x, *nu = x + AH_NQ;
    int j, st, pend = pendulum_carried(w), lag = rotor_lag_on(w);
    if (!f) f = &fl;
    if (!ev) ev = &evl;
    if (!kin) {
        st = ah_world_kinematics(w, xi, nu, &kl);
        if (st != AH_OK) return st;
        kin = &kl;
    }
    eval_forces(w, kin, x + AH_PLANT_NX, wind_W, f);
    world_input(w, in, xi, kin, f, &pin, tau_joint);
    st = ah_plant_rhs(&w->vehicle, active_model(w), &w->plant_cfg, &pin, h, xi, nu, x + AH_NQ + AH_NV, &kin->pose,
                      tau_joint, ev);
    if (st != AH_OK) return st;
    ah_plant_xi_nu_deriv(x, ev->nu_dot, xd);
    for (j = 0; j < AH_NUM_ROTORS; ++j) xd[AH_NQ + AH_NV + j] = lag ? ev->rotor_w_dot[j] : 0.0;
    for (j = 0; j < 3; ++j) {
        double *pd = xd + AH_PLANT_NX;
        if (pend) {
            pd[j] = x[AH_PLANT_NX + 3 + j];
            pd[3 + j] = (f->rope_f_W[j] + f->pallet_f_W[j]) / w->wp.pallet_mass;
        } else {
            pd[j] = pd[3 + j] = 0.0;
        }
    }
    xd[AH_PLANT_NX + 5] -= pend ? w->vehicle.gravity : 0.0;
    return AH_OK;
}

static int deriv(const ah_world_t *w, const ah_plant_input_t *in, const ah_plant_hold_t *h, const double wind_W[3],
                 const double x[WORLD_NX], double xd[WORLD_NX])
{
    return deriv_full(w, in, h, wind_W, x, xd, NULL, NULL, NULL);
}

/* The step's input checks (the world's, then the plant's) and its held part h. */
static int check_step_input(const ah_world_t *w, const ah_plant_input_t *in, double dt, ah_plant_hold_t *h)
{
    int st;
    if (!w || !in) return AH_ERR_ARG;
    if (!isfinite(dt)) return AH_ERR_NONFINITE;
    if (!(dt > 0.0)) return AH_ERR_RANGE;
    /* the plant's check reads the hook force only with its hook_force on (the world's
     * is), after the throttle's range: read here first, every non-finite input is
     * AH_ERR_NONFINITE before any range */
    if (!finite3(in->f_hook_W)) return AH_ERR_NONFINITE;
    st = ah_plant_check_input(&w->plant_cfg, in);
    if (st != AH_OK) return st;
    return ah_plant_hold(&w->vehicle, &w->plant_cfg, in, h);
}

/* Capture volume test in the pallet frame (see ah_world.h). */
static int in_loop(const ah_world_t *w, const double hook_W[3])
{
    const ah_world_params_t *wp = &w->wp;
    double d[3], c = cos(w->pallet.yaw), s = sin(w->pallet.yaw), xp, yp, zp;
    int j;
    for (j = 0; j < 3; ++j) d[j] = hook_W[j] - w->pallet.pos_W[j];
    xp = c * d[0] + s * d[1];
    yp = -s * d[0] + c * d[1];
    zp = d[2];
    return fabs(xp) < 0.5 * wp->loop_width && fabs(yp) < 0.5 * wp->loop_depth && zp > wp->pallet_size[2] &&
           zp < wp->pallet_size[2] + wp->loop_height;
}

/* [bottom position, velocity] of the pallet as stored in the world */
static void pallet_vector(const ah_world_t *w, double pal[6])
{
    int j;
    for (j = 0; j < 3; ++j) {
        pal[j] = w->pallet.pos_W[j];
        pal[3 + j] = w->pallet.vel_W[j];
    }
}

/* The step's start state x0: the plant's (rotor speeds = the command without rotor lag)
 * and the pallet's */
static void start_state(const ah_world_t *w, const ah_plant_hold_t *h, double x0[WORLD_NX])
{
    int j;
    for (j = 0; j < AH_NQ; ++j) x0[j] = w->plant.xi[j];
    for (j = 0; j < AH_NV; ++j) x0[AH_NQ + j] = w->plant.nu[j];
    for (j = 0; j < AH_NUM_ROTORS; ++j) /* instantaneous rotors (as ah_plant_step): the speeds are the command */
        x0[AH_NQ + AH_NV + j] = rotor_lag_on(w) ? w->plant.rotor_w[j] : h->rotor_w_cmd[j];
    pallet_vector(w, x0 + AH_PLANT_NX);
}

/* The first RK4 stage from the cache of a world bytewise as the last truth left it
 * (the caller compared): the derivative that truth evaluated at this very state holds
 * when the inputs the derivative reads are the same. With rotor lag the rotor speeds are state, so of the
 * throttle only the rotors' own rate reads it: recomputed (without lag the throttle
 * sets the speeds: never from the cache). 1: k1 filled; 0: evaluate it. */
static int k1_from_cache(const ah_world_t *w, const ah_world_cache_t *c, const ah_plant_input_t *in,
                         const ah_plant_hold_t *h, double k1[WORLD_NX])
{
    ah_plant_input_t a = *in, b = c->in;
    int j;
    double wd[AH_NUM_ROTORS];
    if (!rotor_lag_on(w)) return 0;
    for (j = 0; j < AH_NUM_ROTORS; ++j) a.throttle[j] = b.throttle[j] = 0.0;
    if (memcmp(&a, &b, sizeof a) != 0) return 0;
    ah_rotor_lag_rate(&w->vehicle, h->rotor_w_cmd, w->plant.rotor_w, wd);
    for (j = 0; j < WORLD_NX; ++j) k1[j] = c->xd[j];
    for (j = 0; j < AH_NUM_ROTORS; ++j) k1[AH_NQ + AH_NV + j] = wd[j];
    return 1;
}

/* Discrete updates after the continuous step: anchors, pallet events, turbulence; k
 * gets the kinematics at the new state (the updates leave them as they are). */
static int post_step(ah_world_t *w, double dt, ah_world_kin_t *k)
{
    world_forces_t f;
    double wind[3], pal[6];
    int i, j, st;
    wind_at(w, w->plant.t, wind);
    pallet_vector(w, pal);
    st = ah_world_kinematics(w, w->plant.xi, w->plant.nu, k);
    if (st != AH_OK) return st;
    eval_forces(w, k, pal, wind, &f);
    for (i = 0; i < AH_WORLD_NFEET; ++i) { /* clear feet: what the updates do out of contact */
        if (k->feet_clear) ah_contact_state_init(&w->feet[i]);
        else ah_contact_update(&w->wp.gear, &w->feet[i], w->wp.ground_z, k->foot_W + 3 * i, k->foot_v_W + 3 * i);
    }
    ah_contact_update(&w->wp.hook, &w->hook, w->wp.ground_z, k->hook_W, k->hook_v_W);
    if (pallet_resting(w)) {
        for (i = 0; i < AH_WORLD_NFEET; ++i) {
            if (k->feet_clear) ah_contact_box_state_init(&w->pallet_feet[i]);
            else ah_contact_box_update(&w->wp.pallet_body, &w->pallet_feet[i], &w->pallet_box, k->foot_W + 3 * i,
                                       k->foot_v_W + 3 * i);
        }
        ah_contact_box_update(&w->wp.hook, &w->pallet_hook, &w->pallet_box, k->hook_W, k->hook_v_W);
    }
    w->last_event = AH_PALLET_NONE;
    if (w->wp.pallet_enabled) {
        ah_pallet_state_t *pl = &w->pallet;
        if (pl->carried) {
            int placed;
            ah_contact_update(&w->wp.pallet_ground, &pl->ground, w->wp.ground_z, f.pallet_p_W, f.pallet_v_W);
            for (j = 0; j < 3; ++j) {
                pl->pos_W[j] = f.pallet_p_W[j];
                pl->vel_W[j] = f.pallet_v_W[j];
            }
            /* rigid: the ground carries the whole weight, the loop is slack, the pallet is
             * placed; pendulum: rope slack, pallet on the ground and the hook out of the loop */
            placed = w->wp.pallet_pendulum ? (!f.rope_taut && f.pallet_fn > 0.0 && !in_loop(w, k->hook_W))
                                           : (f.pallet_fn >= w->wp.pallet_mass * w->vehicle.gravity);
            if (placed) {
                pl->carried = 0;
                pl->pos_W[2] = w->wp.ground_z;
                for (j = 0; j < 3; ++j) pl->vel_W[j] = 0.0;
                ah_contact_state_init(&pl->ground);
                ah_world_rest_pallet_box(w); /* an obstacle again, where it was set down */
                w->last_event = AH_PALLET_RELEASED;
                w->n_releases++;
            }
        } else if (k->hook_v_W[2] > w->wp.catch_speed && pl->hook_prev_valid &&
                   pl->hook_prev_z_P > w->wp.pallet_size[2] && in_loop(w, k->hook_W)) {
            double d[3];
            pl->carried = 1;
            for (j = 0; j < 3; ++j) {
                pl->offset_W[j] = pl->pos_W[j] - k->hook_W[j];
                pl->vel_W[j] = w->wp.pallet_pendulum ? 0.0 : k->hook_v_W[j];
                d[j] = k->hook_W[j] - pl->pos_W[j];
            }
            /* the loop's bar on the hook hangs the CoM size_z/2 + loop_height below it */
            d[2] -= 0.5 * w->wp.pallet_size[2];
            pl->rope_length = 0.5 * w->wp.pallet_size[2] + w->wp.loop_height;
            if (ah_v3_norm(d) > pl->rope_length) pl->rope_length = ah_v3_norm(d);
            ah_contact_state_init(&pl->ground);
            /* it was resting: keep it anchored where it stood while it still touches */
            pl->ground.anchor_W[0] = pl->pos_W[0];
            pl->ground.anchor_W[1] = pl->pos_W[1];
            pl->ground.anchor_W[2] = w->wp.ground_z;
            pl->ground.active = 1;
            for (i = 0; i < AH_WORLD_NFEET; ++i) ah_contact_box_state_init(&w->pallet_feet[i]);
            ah_contact_box_state_init(&w->pallet_hook); /* carried: no obstacle */
            w->last_event = AH_PALLET_CAUGHT;
            w->n_catches++;
        }
        pl->hook_prev_z_P = k->hook_W[2] - pl->pos_W[2];
        pl->hook_prev_valid = 1;
    }
    {
        double v = ah_v3_norm(w->wp.wind_mean_W);
        if (v < w->wp.turb_airspeed_min) v = w->wp.turb_airspeed_min;
        for (j = 0; j < 3; ++j) {
            if (w->wp.turb_sigma[j] > 0.0) {
                double a = exp(-v * dt / w->wp.turb_length[j]);
                w->turb_W[j] = a * w->turb_W[j] + w->wp.turb_sigma[j] * sqrt(1.0 - a * a) * ah_rng_normal(&w->rng);
            } else {
                w->turb_W[j] = 0.0;
            }
        }
    }
    return AH_OK;
}

/* The truth at the current state; xd gets the world derivative behind it */
static int truth_eval(const ah_world_t *w, const ah_plant_input_t *in, const ah_plant_hold_t *h,
                      const ah_world_kin_t *kin, ah_world_truth_t *tr, double xd[WORLD_NX])
{
    ah_world_kin_t kl;
    world_forces_t f;
    ah_plant_eval_t ev;
    double wind[3], a[3], q[4], x[WORLD_NX];
    int i, j, st;
    if (!kin) {
        st = ah_world_kinematics(w, w->plant.xi, w->plant.nu, &kl);
        if (st != AH_OK) return st;
        kin = &kl;
    }
    wind_at(w, w->plant.t, wind);
    for (j = 0; j < AH_NQ; ++j) x[j] = w->plant.xi[j];
    for (j = 0; j < AH_NV; ++j) x[AH_NQ + j] = w->plant.nu[j];
    for (j = 0; j < AH_NUM_ROTORS; ++j) x[AH_NQ + AH_NV + j] = w->plant.rotor_w[j];
    pallet_vector(w, x + AH_PLANT_NX);
    st = deriv_full(w, in, h, wind, x, xd, kin, &f, &ev);
    if (st != AH_OK) return st;
    tr->t = w->plant.t;
    for (j = 0; j < AH_NQ; ++j) tr->xi[j] = w->plant.xi[j];
    for (j = 0; j < AH_NV; ++j) {
        tr->nu[j] = w->plant.nu[j];
        tr->nu_dot[j] = ev.nu_dot[j];
    }
    for (j = 0; j < AH_NUM_ROTORS; ++j) tr->rotor_w[j] = w->plant.rotor_w[j];
    for (j = 0; j < 4; ++j) q[j] = w->plant.xi[3 + j];
    a[0] = ev.nu_dot[0];
    a[1] = ev.nu_dot[1];
    a[2] = ev.nu_dot[2] + w->vehicle.gravity; /* a_W - g_W, g_W = [0, 0, -g] */
    ah_quat_rotate_inv(q, a, tr->specific_force_B);
    for (j = 0; j < 3; ++j) {
        tr->omega_B[j] = w->plant.nu[3 + j];
        tr->hook_W[j] = kin->hook_W[j];
        tr->hook_vel_W[j] = kin->hook_v_W[j];
        tr->hook_force_W[j] = f.hook_f_W[j];
        tr->pallet_force_W[j] = f.pallet_f_W[j];
        tr->wind_force_W[j] = f.wind_f_W[j];
        tr->pallet_pos_W[j] = w->pallet.carried ? f.pallet_p_W[j] : w->pallet.pos_W[j];
        tr->pallet_vel_W[j] = f.pallet_v_W[j];
        tr->wind_W[j] = wind[j];
        tr->rope_force_W[j] = f.rope_f_W[j];
    }
    tr->rope_taut = f.rope_taut;
    for (i = 0; i < AH_WORLD_NFEET * 3; ++i) tr->foot_force_W[i] = f.foot_f_W[i];
    for (i = 0; i < AH_WORLD_NFEET; ++i) tr->foot_contact[i] = f.foot_fn[i] > 0.0;
    tr->hook_contact = f.hook_fn > 0.0;
    tr->pallet_contact = f.hook_box_fn > 0.0 ? AH_WORLD_PALLET_CONTACT_HOOK : 0;
    for (j = 0; j < 3; ++j) tr->pallet_body_force_W[j] = f.hook_box_f_W[j];
    for (i = 0; i < AH_WORLD_NFEET; ++i) {
        if (f.foot_box_fn[i] > 0.0) tr->pallet_contact |= 1 << i;
        for (j = 0; j < 3; ++j) tr->pallet_body_force_W[j] += f.foot_box_f_W[3 * i + j];
    }
    tr->pallet_carried = w->wp.pallet_enabled && w->pallet.carried;
    tr->pallet_event = AH_PALLET_NONE;
    tr->pallet_yaw = w->pallet.yaw;
    return AH_OK;
}

int ah_world_truth(const ah_world_t *w, const ah_plant_input_t *in, ah_world_truth_t *tr)
{
    double xd[WORLD_NX];
    ah_plant_hold_t h;
    int st;
    if (!w || !in || !tr) return AH_ERR_ARG;
    st = check_step_input(w, in, 1.0, &h);
    if (st != AH_OK) return st;
    return truth_eval(w, in, &h, NULL, tr, xd);
}

/* The parts of ah_world_t a step changes (restored when a step fails late). */
typedef struct {
    ah_plant_state_t plant;
    ah_contact_state_t feet[AH_WORLD_NFEET];
    ah_contact_state_t hook;
    ah_pallet_state_t pallet;
    double turb_W[3];
    ah_rng_t rng;
    int last_event;
    long n_catches, n_releases;
    ah_contact_box_t pallet_box;
    ah_contact_box_state_t pallet_feet[AH_WORLD_NFEET];
    ah_contact_box_state_t pallet_hook;
} world_mutable_t;

/* the members of world_mutable_t, each named alike in ah_world_t: save and restore copy them */
#define WORLD_MUTABLE(X)                                                                              \
    X(plant) X(feet) X(hook) X(pallet) X(turb_W) X(rng) X(last_event) X(n_catches) X(n_releases)      \
    X(pallet_box) X(pallet_feet) X(pallet_hook)
#define WORLD_COPY(f) memcpy(&dst->f, &src->f, sizeof dst->f);

static void save_mutable(const ah_world_t *src, world_mutable_t *dst) { WORLD_MUTABLE(WORLD_COPY) }

static void restore_mutable(ah_world_t *dst, const world_mutable_t *src) { WORLD_MUTABLE(WORLD_COPY) }

static void copy_mutable(ah_world_t *dst, const ah_world_t *src) { WORLD_MUTABLE(WORLD_COPY) }

int ah_world_step_cached(ah_world_t *w, ah_world_cache_t *cache, const ah_plant_input_t *in, double dt,
                         ah_world_truth_t *truth)
{
    double x0[WORLD_NX], x1[WORLD_NX], xs[WORLD_NX];
    double k1[WORLD_NX], k2[WORLD_NX], k3[WORLD_NX], k4[WORLD_NX], xd[WORLD_NX];
    double wind[3];
    world_mutable_t backup;
    ah_world_kin_t kin;
    ah_plant_hold_t h;
    int j, st, same = 0;
    st = check_step_input(w, in, dt, &h);
    if (st != AH_OK) return st;
    start_state(w, &h, x0);
    wind_at(w, w->plant.t, wind); /* zero-order hold over the step, like the inputs */
    if (cache) same = cache->valid && memcmp(&cache->world, w, sizeof *w) == 0;
    if (!(same && k1_from_cache(w, cache, in, &h, k1))) {
        st = deriv(w, in, &h, wind, x0, k1);
        if (st != AH_OK) return st;
    }
    if (cache) cache->valid = 0;
    AH_UNROLL
    for (j = 0; j < WORLD_NX; ++j) xs[j] = x0[j] + 0.5 * dt * k1[j];
    st = deriv(w, in, &h, wind, xs, k2);
    if (st != AH_OK) return st;
    AH_UNROLL
    for (j = 0; j < WORLD_NX; ++j) xs[j] = x0[j] + 0.5 * dt * k2[j];
    st = deriv(w, in, &h, wind, xs, k3);
    if (st != AH_OK) return st;
    AH_UNROLL
    for (j = 0; j < WORLD_NX; ++j) xs[j] = x0[j] + dt * k3[j];
    st = deriv(w, in, &h, wind, xs, k4);
    if (st != AH_OK) return st;
    AH_UNROLL
    for (j = 0; j < WORLD_NX; ++j) x1[j] = x0[j] + dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    st = ah_quat_normalize(x1 + 3);
    if (st != AH_OK) return st;
    if (!ah_all_finite(x1, WORLD_NX)) return AH_ERR_NONFINITE;
    if (!same) save_mutable(w, &backup); /* else the cache's copy of the world is the backup */
    for (j = 0; j < AH_NQ; ++j) w->plant.xi[j] = x1[j];
    for (j = 0; j < AH_NV; ++j) w->plant.nu[j] = x1[AH_NQ + j];
    for (j = 0; j < AH_NUM_ROTORS; ++j) w->plant.rotor_w[j] = x1[AH_NQ + AH_NV + j];
    if (pendulum_carried(w))
        for (j = 0; j < 3; ++j) {
            w->pallet.pos_W[j] = x1[AH_PLANT_NX + j];
            w->pallet.vel_W[j] = x1[AH_PLANT_NX + 3 + j];
        }
    w->plant.t += dt;
    st = post_step(w, dt, &kin);
    if (st == AH_OK && truth) {
        st = truth_eval(w, in, &h, &kin, truth, xd);
        if (st == AH_OK) truth->pallet_event = w->last_event;
    }
    if (st != AH_OK) {
        if (same) copy_mutable(w, &cache->world);
        else restore_mutable(w, &backup);
        return st;
    }
    if (cache && truth) {
        /* padding too: the next memcmp sees the same bytes. When the world matched the
         * cache at the start, only what a step changes (world_mutable_t) differs now; a
         * byte missed here would only make the next step evaluate k1 itself. */
        if (same) copy_mutable(&cache->world, w);
        else memcpy(&cache->world, w, sizeof *w);
        cache->in = *in;
        for (j = 0; j < WORLD_NX; ++j) cache->xd[j] = xd[j];
        cache->valid = 1;
    }
    return AH_OK;
}

int ah_world_step(ah_world_t *w, const ah_plant_input_t *in, double dt, ah_world_truth_t *truth)
{
    return ah_world_step_cached(w, NULL, in, dt, truth);
}

int ah_world_run(ah_world_t *w, const ah_plant_input_t *in, double dt, long n, ah_world_truth_t *truth)
{
    long k;
    int last = AH_PALLET_NONE;
    if (n < 0) return AH_ERR_RANGE;
    for (k = 0; k < n; ++k) {
        int st = ah_world_step(w, in, dt, (k == n - 1) ? truth : NULL);
        if (st != AH_OK) return st;
        if (w->last_event != AH_PALLET_NONE) last = w->last_event;
    }
    if (truth && n > 0) truth->pallet_event = last;
    return AH_OK;
}
