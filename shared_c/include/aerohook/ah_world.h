/* ah_world.h — the simulated world around the plant: flat ground under the
 * landing-gear feet and the hook, a payload pallet the hook can catch, carry and
 * place, and wind. The firmware-in-the-loop simulators (SITL on the host, HIL
 * against a Teensy) wire sensors and actuators to one ah_world_t.
 *
 * Integration: the world runs its own RK4 step over the plant's right-hand side
 * (ah_plant_eval), evaluating the contact forces at every stage so the stiff ground
 * springs stay inside RK4's stability region (k = 5000 N/m per foot on 1.6 kg gives
 * ~110 rad/s; dt <= 5 ms is fine). Contact anchors (ah_contact.h), the pallet state
 * machine and the turbulence filter advance once per step, after the RK4 update.
 *
 * Forces: feet -> f_ext_W / tau_ext_W on the base (they are fixed on {B}); hook
 * contact and the carried pallet's ground contact -> f_hook_W (through the hook
 * Jacobian, ah_plant.h); wind -> f_ext_W as the drag of eq 7.1 on the air-relative
 * velocity: f = -A (v_W - w_W), i.e. an extra +A w_W on top of the plant's -A v_W.
 *
 * Pallet (thesis 2.3: a cuboid with a large loop on top). Frame {P}: origin at the
 * bottom centre, z up, turned by yaw about z_W. The loop spans x_P in the plane
 * y_P = 0; its capture volume is the opening under the loop's bar:
 *   |x_P| < loop_width/2, |y_P| < loop_depth/2, size_z < z_P < size_z + loop_height.
 * Catch: the hook point inside that volume moving upward faster than catch_speed,
 * having been above the pallet's top at the previous step (it came in through the
 * opening, not up through the pallet's body, e.g. on a take-off from above it).
 * Carried, two models (pallet_pendulum):
 *  0 rigid: the pallet is a point mass at the hook (the vehicle model switches to
 *    one whose link 2 holds the extra mass, first moment and parallel-axis inertia;
 *    the quasi-static limit of the hook's pendulum, thesis 2.2), hanging at the offset it
 * had from the hook at the catch (the catch keeps the vehicle's velocity: the
 * pallet's jump to the hook's speed is not fed back as an impulse, an error of
 * m_p v_hook, small at catch speeds); its bottom meets the ground through its own
 * contact, whose force acts at the hook. Release (placing): when that ground force
 * carries the pallet's whole weight (the loop goes slack), the pallet rests where
 * it is; lifting the hook again while still inside the loop catches it again, so it
 * stays placed once the hook has moved out.
 *  1 pendulum (thesis 2.2: the hook "allows it to swing like a pendulum"): the pallet
 *    is its own point mass (state integrated with the vehicle's in the same RK4)
 *    hanging from the hook by a tension-only spring-damper "rope" from the hook to
 *    its CoM (bottom + size_z/2), of length size_z/2 + loop_height (the loop's bar
 *    on the hook; longer if the hook caught it farther away). The rope's pull acts
 *    on the hook through f_hook_W; the pallet's own ground contact holds it until the
 *    rope tightens. Release: the rope slack, the pallet on the ground and the hook
 *    out of the loop's capture volume (around the pallet's current position).
 * Either way the pallet does not tilt.
 * Resting pallet as an obstacle: while not carried its cuboid (size, bottom centre
 * pos_W, yaw) pushes the 4 feet and the hook point out of its body (ah_contact_box.h:
 * the face of least penetration at first touch, the top for anything coming from
 * above, with the ground's spring-damper and anchored stick-slip friction on that
 * face), evaluated at every RK4 stage like the ground. Feet use pallet_body; the hook
 * uses its own law (hook: the light link 2, ~9 g at the hook, bounds the stiffness
 * and damping that stay stable at 1 kHz). The equal and opposite force on the pallet
 * is not applied: it rests on the ground and is heavy compared to a touch, so it
 * stays put (no sliding or tipping under a foot). The loop's capture volume lies
 * above the top face, so a hook inside it never touches the body and catches as
 * before; a hook entering the body from the side or the top is pushed out. The
 * carried pallet is no obstacle (it hangs from the hook).
 *
 * Wind w_W(t) = mean + 1-cosine gust + turbulence. Gust: amp/2 (1 - cos(2 pi (t -
 * t0)/T)) for t0 <= t <= t0 + T. Turbulence: per axis the exact discretization of
 * a first-order (Dryden-like longitudinal) shaping filter, u <- a u + sigma
 * sqrt(1 - a^2) n, a = exp(-V dt / L), V = max(|mean|, turb_airspeed_min), n a
 * seeded normal deviate (ah_rng): stationary std sigma, correlation time L/V. */
#ifndef AH_WORLD_H
#define AH_WORLD_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_contact.h"
#include "aerohook/ah_contact_box.h"
#include "aerohook/ah_dynamics.h"
#include "aerohook/ah_params.h"
#include "aerohook/ah_plant.h"
#include "aerohook/ah_rng.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AH_WORLD_NFEET 4

#define AH_PALLET_NONE 0     /* pallet_event: nothing happened this step */
#define AH_PALLET_CAUGHT 1
#define AH_PALLET_RELEASED 2

/* ah_world_truth_t.pallet_contact: bit i (1 << i) = foot i, this bit = the hook on the resting pallet's body */
#define AH_WORLD_PALLET_CONTACT_HOOK 16

typedef struct {
    double ground_z;                       /* ground plane height in {W} [m] */
    double feet_B[AH_WORLD_NFEET * 3];     /* landing-gear contact points in {B} [m], row i */
    ah_contact_params_t gear;              /* feet on the ground */
    ah_contact_params_t hook;              /* hook point on the ground */
    int pallet_enabled;                    /* 0: no pallet in the world */
    double pallet_mass;                    /* [kg] */
    double pallet_size[3];                 /* cuboid along x_P, y_P, z_P [m] */
    double loop_width;                     /* inner span of the loop along x_P [m] */
    double loop_height;                    /* inner height of the loop above the top [m] */
    double loop_depth;                     /* capture thickness across the loop plane [m] */
    double catch_speed;                    /* min upward hook speed for a catch [m/s] */
    ah_contact_params_t pallet_ground;     /* carried pallet's bottom on the ground */
    ah_contact_params_t pallet_body;       /* feet on the resting pallet's body (the hook uses hook) */
    int pallet_pendulum;                   /* 1: hangs on a tension-only rope and swings; 0: rigid at the hook */
    double rope_stiffness;                 /* pendulum: rope spring [N/m] */
    double rope_damping;                   /* pendulum: rope damper [N s/m] */
    double wind_mean_W[3];                 /* [m/s] */
    double gust_amp_W[3];                  /* 1-cosine gust peak [m/s] */
    double gust_start;                     /* t0 [s] */
    double gust_duration;                  /* T [s]; <= 0: no gust */
    double turb_sigma[3];                  /* turbulence std per world axis [m/s] */
    double turb_length[3];                 /* scale lengths L [m] */
    double turb_airspeed_min;              /* floor on V for the correlation time [m/s] */
} ah_world_params_t;

typedef struct {
    int carried;                 /* 1: hanging on the hook */
    double pos_W[3];             /* bottom centre [m] */
    double vel_W[3];             /* [m/s] (zero at rest) */
    double yaw;                  /* heading of x_P about z_W [rad] */
    double offset_W[3];          /* carried: bottom centre minus hook point [m] */
    ah_contact_state_t ground;   /* carried: bottom on the ground */
    double rope_length;          /* pendulum: unstretched hook-to-CoM distance [m] */
    double hook_prev_z_P;        /* hook height above the pallet bottom after the last step */
    int hook_prev_valid;         /* 0 right after set_state / set_pallet */
} ah_pallet_state_t;

typedef struct {
    ah_vehicle_t vehicle;
    ah_dyn_model_t model_free;   /* the vehicle alone */
    ah_dyn_model_t model_loaded; /* link 2 holding the pallet at the hook */
    ah_plant_config_t plant_cfg; /* the caller's, with hook_force switched on */
    ah_world_params_t wp;
    ah_plant_state_t plant;
    ah_contact_state_t feet[AH_WORLD_NFEET];
    ah_contact_state_t hook;
    ah_pallet_state_t pallet;
    double turb_W[3];            /* turbulence component of the wind [m/s] */
    ah_rng_t rng;
    int last_event;              /* AH_PALLET_* of the last step */
    long n_catches, n_releases;  /* pallet events since init */
    ah_contact_box_t pallet_box; /* the resting pallet's cuboid (re-set whenever it is put down) */
    ah_contact_box_state_t pallet_feet[AH_WORLD_NFEET]; /* feet on the resting pallet's body */
    ah_contact_box_state_t pallet_hook;                 /* hook on the resting pallet's body */
} ah_world_t;

/* The physical truth after a step (what sensor simulators and logs read). */
typedef struct {
    double t;
    double xi[AH_NQ];
    double nu[AH_NV];
    double rotor_w[AH_NUM_ROTORS];
    double nu_dot[AH_NV];                  /* [a_W, omega_dot_B, theta_ddot] */
    double specific_force_B[3];            /* R^T (a_W - g_W) at the base CoM (IMU there) */
    double omega_B[3];
    double hook_W[3];
    double hook_vel_W[3];
    double foot_force_W[AH_WORLD_NFEET * 3];
    double hook_force_W[3];                /* ground on the hook */
    double pallet_force_W[3];              /* ground on the carried pallet */
    double wind_force_W[3];
    int foot_contact[AH_WORLD_NFEET];
    int hook_contact;
    int pallet_carried;
    int pallet_event;                      /* AH_PALLET_* of the last step */
    double pallet_pos_W[3];
    double pallet_vel_W[3];
    double pallet_yaw;
    double wind_W[3];
    double rope_force_W[3];                /* pendulum: rope on the pallet (the hook feels minus this) */
    int rope_taut;                         /* pendulum: the rope is stretched beyond its length */
    int pallet_contact;                    /* resting pallet's body touched: bit i foot i, AH_WORLD_PALLET_CONTACT_HOOK */
    double pallet_body_force_W[3];         /* sum of the resting pallet's body forces on the vehicle (feet + hook) */
} ah_world_truth_t;

/* AH_OK or AH_ERR_NONFINITE / AH_ERR_RANGE for a bad world description. */
int ah_world_params_check(const ah_world_params_t *wp);

/* Validate, build both vehicle models, seed the RNG; the vehicle starts at rest at
 * the origin (identity attitude, joints 0, rotors stopped) and the pallet at the
 * origin, resting (an obstacle: move it with ah_world_set_pallet before standing the
 * vehicle there). On failure w is left unusable and the status returned. */
int ah_world_init(ah_world_t *w, const ah_vehicle_t *p, const ah_plant_config_t *cfg,
                  const ah_world_params_t *wp, uint64_t seed);

/* Replace the vehicle state (contact anchors re-form on the next step). */
int ah_world_set_state(ah_world_t *w, const ah_plant_state_t *s);

/* Put the pallet down at rest: bottom centre pos_W (z is forced to ground_z), yaw. */
int ah_world_set_pallet(ah_world_t *w, const double pos_W[3], double yaw);

/* Advance by dt with the inputs held (the caller's f_ext_W / tau_ext_W / f_hook_W
 * add to the world's forces). Bad inputs, dt <= 0 or a non-finite result return
 * the status and leave w unchanged. truth (may be NULL) gets the new state. */
int ah_world_step(ah_world_t *w, const ah_plant_input_t *in, double dt, ah_world_truth_t *truth);

/* What a caller that steps with the truth may keep between steps (zero it to start):
 * the truth's derivative at the state it leaves is the next step's first RK4 stage
 * whenever the world is bytewise unchanged since and the inputs it reads are the same
 * (with rotor lag the throttle reaches only the rotors' own rate, recomputed). The SITL
 * holds the servo currents over a bus cycle, so most of its steps save one of the five
 * derivative evaluations, with the same results bit for bit. */
typedef struct {
    int valid;
    ah_world_t world;                      /* the world as the last truth left it */
    ah_plant_input_t in;                   /* that truth's input */
    double xd[AH_PLANT_NX + 6];            /* its derivative: plant, then pallet position and velocity */
} ah_world_cache_t;

/* ah_world_step with the cache (NULL: none). */
int ah_world_step_cached(ah_world_t *w, ah_world_cache_t *cache, const ah_plant_input_t *in, double dt,
                         ah_world_truth_t *truth);

/* n steps; stops at the first failure (w at the last good step). */
int ah_world_run(ah_world_t *w, const ah_plant_input_t *in, double dt, long n, ah_world_truth_t *truth);

/* The truth at the current state for these inputs (pallet_event = NONE). */
int ah_world_truth(const ah_world_t *w, const ah_plant_input_t *in, ah_world_truth_t *truth);

#ifdef __cplusplus
}
#endif
#endif /* AH_WORLD_H */
