/* ah_uam_ctrl.h — manipulator-aware flight + arm control: one call per control
 * period from the estimated state (xi, nu) and the setpoints to throttles[4] and
 * Dynamixel goal currents[2].
 *
 * Per call (all at the same rate):
 *  1. arm reference: ah_arm_traj_step towards the joint targets;
 *  2. position loop (ah_ctrl_position_ex) -> desired base acceleration a_cmd_W and
 *     attitude setpoint; the arm's share of the force from the last call's inverse
 *     dynamics is added before the tilt limit, so the thrust points where the whole
 *     vehicle (not a rigid stand-in) needs it;
 *  3. rate loop (ah_ctrl_rate_accel) -> desired body angular acceleration alpha_B;
 *     arm loop (ah_arm_accel_cmd) -> desired joint accelerations;
 *  4. feed-forward: ah_rnea at the current state with nu_dot = [a_cmd_W, alpha_B,
 *     theta_ddot_cmd] gives u_B = [f_B, tau_B, tau_J]: the body wrench the rotors
 *     must produce and the joint torques. The rotors only make force along z_B, so
 *     thrust = f_B . z_B and the request is [thrust, tau_B]; tau_J -> currents;
 *  5. allocation (ah_alloc_solve) -> throttles; its saturation flags freeze the
 *     integrators on the next call (anti-windup), as do a thrust clamped to
 *     [thrust_min, thrust_max] (position loop) and a clamped joint current.
 * Without AH_UAM_FF_BASE the base falls back to the rigid controller (thrust from
 * mass (a - g) along z_B, tau = J alpha + omega x J omega); without AH_UAM_FF_JOINT
 * the joints get tau = inertia_nom theta_ddot_cmd (plain PD + I, gravity left to
 * the integrator). */
#ifndef AH_UAM_CTRL_H
#define AH_UAM_CTRL_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_params.h"
#include "aerohook/ah_dynamics.h"
#include "aerohook/ah_alloc.h"
#include "aerohook/ah_control.h"
#include "aerohook/ah_arm_ctrl.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bits of ah_uam_ctrl_t.ff */
#define AH_UAM_FF_BASE 1   /* inverse-dynamics thrust / torque for the base */
#define AH_UAM_FF_JOINT 2  /* inverse-dynamics joint torques */

/* Configuration: the vehicle, its precomputed models and all gains. Built once
 * by ah_uam_init; fields may be tuned afterwards (not the models). */
/* time constant of the joint-acceleration estimate used by the base feed-forward [ms] */
#define AH_UAM_JOINT_ACC_TAU_MS 20

typedef struct {
    ah_vehicle_t vehicle;
    ah_dyn_model_t model;
    ah_alloc_t alloc;
    ah_ctrl_gains_t base;
    ah_arm_gains_t arm;
    int ff;                   /* AH_UAM_FF_* bits */
} ah_uam_ctrl_t;

typedef struct {
    ah_ctrl_state_t base;
    ah_arm_state_t arm;
    double f_arm_W[3];        /* arm's share of the rotor force from the last call [N] */
    int alloc_flags;          /* last AH_ALLOC_* flags (anti-windup) */
    int arm_flags;            /* last AH_ARM_* flags */
    int thrust_limited;       /* last collective thrust hit thrust_min / thrust_max */
    /* the joints' ACTUAL acceleration (filtered difference of the measured rates): the
     * base feed-forward needs the reaction of what the servos do, which lags what the
     * arm loop commands */
    double theta_dot_prev[AH_NUM_JOINTS];
    double theta_ddot_est[AH_NUM_JOINTS];
    int have_theta_dot;
} ah_uam_state_t;

typedef struct {
    double p[3], v[3], a[3];  /* base position, velocity, acceleration feed-forward, {W} */
    double yaw;               /* heading [rad] */
    double joint_target[AH_NUM_JOINTS]; /* [rad], clamped inside the joint limits */
} ah_uam_setpoint_t;

typedef struct {
    double throttle[AH_NUM_ROTORS];        /* [%] */
    double joint_current[AH_NUM_JOINTS];   /* Dynamixel goal currents [A] */
    double wrench[4];                      /* [T, tau_B] requested from the allocation */
    double achieved[4];                    /* what the allocation delivers */
    double u_ff[AH_NV];                    /* inverse-dynamics u_B (zeros with ff off) */
    double nu_dot_cmd[AH_NV];              /* [a_cmd_W, alpha_B, theta_ddot_cmd] */
    double q_des[4];                       /* attitude setpoint */
    double joint_ref[AH_NUM_JOINTS];       /* trajectory reference angle [rad] */
    double joint_ref_vel[AH_NUM_JOINTS];   /* [rad/s] */
    double joint_torque[AH_NUM_JOINTS];    /* torque before the current conversion [N m] */
    int alloc_flags;                       /* AH_ALLOC_* */
    int arm_flags;                         /* AH_ARM_* */
    int thrust_limited;                    /* thrust clamped to [thrust_min, thrust_max] */
} ah_uam_output_t;

/* Defaults from the vehicle: ah_ctrl_default_gains, ah_arm_default_gains, both
 * feed-forwards on. AH_ERR_RANGE for an unphysical vehicle. */
int ah_uam_init(ah_uam_ctrl_t *c, const ah_vehicle_t *p);
void ah_uam_reset(ah_uam_state_t *s);

/* One control period of dt [s]. battery_v <= 0: no voltage compensation. On any
 * error (NULL, dt <= 0, NaN/Inf in xi, nu, the setpoint or battery_v) the state
 * and out are left untouched. */
int ah_uam_step(const ah_uam_ctrl_t *c, ah_uam_state_t *s, const ah_uam_setpoint_t *sp, const double xi[AH_NQ],
                const double nu[AH_NV], double dt, double battery_v, ah_uam_output_t *out);

#ifdef __cplusplus
}
#endif
#endif /* AH_UAM_CTRL_H */
