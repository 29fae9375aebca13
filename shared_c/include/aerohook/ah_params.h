/* ah_params.h — the vehicle's physical parameters as one caller-owned struct.
 *
 * Filled from the single default parameter file host/aerohook/data/params.toml:
 * by aerohook.params (Python) and, for the firmware, from a header generated out
 * of the same file at build time. Every field is SI. */
#ifndef AH_PARAMS_H
#define AH_PARAMS_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_rotation.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AH_NUM_BODIES 3 /* base, link1, link2 */
#define AH_NUM_JOINTS 2
#define AH_NUM_ROTORS 4
#define AH_NUM_DH 3     /* joint 1, joint 2, hook frame */

typedef struct {
    double mass;       /* [kg] */
    double com[3];     /* CoM in the body's own frame ({B}, {L1}, {L2}) [m] */
    double inertia[9]; /* about the CoM, in the body's own frame, row-major [kg m^2] */
} ah_body_t;

typedef struct {
    double gravity;                     /* |g| [m/s^2]; g_W = [0, 0, -gravity] */
    ah_body_t bodies[AH_NUM_BODIES];    /* 0 base {B}, 1 link1 {L1}, 2 link2 {L2} */
    ah_dh_row_t dh[AH_NUM_DH];          /* DH table (docs/conventions.md), rows for joint 1, joint 2, hook */
    double joint_min[AH_NUM_JOINTS];    /* [rad] */
    double joint_max[AH_NUM_JOINTS];    /* [rad] */

    double rotor_pos[AH_NUM_ROTORS * 3]; /* s_i in {B} from the base CoM [m], row i */
    double rotor_spin[AH_NUM_ROTORS];    /* +1 CCW, -1 CW seen from above */
    double k_r;                          /* rotor speed per % throttle [rad/s/%] (eq 3.24) */
    double k_t;                          /* thrust coefficient [N s^2/rad^2] (eq 3.23) */
    double k_tau;                        /* drag-torque coefficient [N m s^2/rad^2] */
    double rotor_lag;                    /* first-order time constant [s] (eq 7.2) */
    double battery_nominal;              /* supply voltage at which k_r holds [V] */
    double esc_pulse_min_us, esc_pulse_max_us;

    double drag_linear[3];               /* f_d = -diag(A) v_W [N s/m] (eq 7.1) */

    double servo_km;                     /* current -> torque [N m/A] (eq 3.39) */
    double servo_iota;                   /* deadband offset [N m] (eq 4.4) */
    double joint_viscous;                /* [N m s/rad] */
    double joint_coulomb;                /* [N m] */
    double encoder_counts;               /* counts per revolution */

    double camera_K[9];                  /* intrinsics (eq 4.8) */
    double camera_pos_B[3];              /* camera centre in {B} [m] */
    double camera_q_BC[4];               /* rotation {C} -> {B} */

    double gyro_noise_density;           /* [rad/s/sqrt(Hz)] */
    double accel_noise_density;          /* [m/s^2/sqrt(Hz)] */
    double gyro_bias_walk;               /* [rad/s^2/sqrt(Hz)] */
    double accel_bias_walk;              /* [m/s^3/sqrt(Hz)] */
} ah_vehicle_t;

/* Sum of the three body masses [kg]. */
double ah_vehicle_total_mass(const ah_vehicle_t *p);
/* AH_OK when every field is finite and physical (masses > 0, inertias symmetric
 * positive definite, k_* > 0, ...), else AH_ERR_RANGE / AH_ERR_NONFINITE. */
int ah_vehicle_check(const ah_vehicle_t *p);

#ifdef __cplusplus
}
#endif
#endif /* AH_PARAMS_H */
