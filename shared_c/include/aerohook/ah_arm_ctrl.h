/* ah_arm_ctrl.h — joint control of the 2-joint Dynamixel arm in current mode.
 *
 * Three steps per control period, each a pure function of caller-owned state:
 *  1. ah_arm_traj_step: an online trapezoidal-velocity generator moves a reference
 *     (position, velocity, acceleration) towards the joint target, never faster
 *     than vel_max / acc_max, with the target clamped to the joint limits minus a
 *     margin (so the reference never drives the joint into its stop).
 *  2. ah_arm_accel_cmd: PD + I on angle and rate around that reference ->
 *     desired joint acceleration theta_ddot_cmd = a_ref + kp e + kd e_dot + I.
 *     Gains are accelerations, so with the inverse dynamics (ah_uam_ctrl.h) this
 *     is computed-torque control and the error dynamics are the same at every
 *     arm configuration.
 *  3. ah_arm_current: joint torque -> Dynamixel goal current through k_m and the
 *     deadband inverse (eqs 3.39, 4.5; ah_servo_current), plus friction
 *     compensation on the reference velocity, clamped to current_max.
 * Nothing allocates; everything lives in the structs below. */
#ifndef AH_ARM_CTRL_H
#define AH_ARM_CTRL_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_params.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bits of the clamp flags */
#define AH_ARM_TARGET_CLAMPED 1  /* a target lay outside the limits minus the margin */
#define AH_ARM_CURRENT_CLAMPED 2 /* a goal current hit current_max (integrator frozen) */

typedef struct {
    double kp[AH_NUM_JOINTS];        /* angle error -> acceleration [1/s^2] */
    double kd[AH_NUM_JOINTS];        /* rate error -> acceleration [1/s] */
    double ki[AH_NUM_JOINTS];        /* integral of the angle error [1/s^3] */
    double i_limit[AH_NUM_JOINTS];   /* integrator clamp as acceleration [rad/s^2] */
    double vel_max[AH_NUM_JOINTS];   /* trajectory speed limit [rad/s] */
    double acc_max[AH_NUM_JOINTS];   /* trajectory acceleration limit [rad/s^2] */
    double joint_min[AH_NUM_JOINTS]; /* joint limits [rad] (from ah_vehicle_t) */
    double joint_max[AH_NUM_JOINTS];
    double limit_margin;             /* targets stay this far inside the limits [rad] */
    double inertia_nom[AH_NUM_JOINTS]; /* joint inertia with the arm hanging [kg m^2]: the
                                        * torque scale when the dynamics feed-forward is off */
    double current_max[AH_NUM_JOINTS]; /* goal-current clamp [A] */
    double friction_v_eps;           /* speed below which the Coulomb compensation fades [rad/s] */
    int friction_comp;               /* 1: add b v_ref + c sat(v_ref / v_eps) to the torque */
    int deadband;                    /* 1: invert the eq 4.5 deadband, 0: eq 3.39 */
} ah_arm_gains_t;

typedef struct {
    double pos[AH_NUM_JOINTS], vel[AH_NUM_JOINTS], acc[AH_NUM_JOINTS]; /* reference */
    int initialized;                 /* 0: the next step starts the reference at theta */
} ah_arm_traj_t;

typedef struct {
    ah_arm_traj_t traj;
    double integ[AH_NUM_JOINTS];     /* integrator, as acceleration [rad/s^2] */
} ah_arm_state_t;

/* Defaults: limits from p, inertia_nom from the hanging arm, ~25 rad/s critically
 * damped error dynamics (well inside 500 Hz), 1 rad/s and 4 rad/s^2 trajectory
 * limits, 0.1 rad margin, current_max 1.0 A (XH430-W210 at 12 V stalls ~1.3 A). */
int ah_arm_default_gains(const ah_vehicle_t *p, ah_arm_gains_t *g);
void ah_arm_reset(ah_arm_state_t *s);

/* Target clamped to [joint_min + margin, joint_max - margin]; returns 1 if it moved. */
int ah_arm_clamp_target(const ah_arm_gains_t *g, int joint, double target, double *clamped);

/* Advance the reference by dt towards target[2] (clamped). theta[2] seeds the
 * reference on the first call after a reset. *flags |= AH_ARM_TARGET_CLAMPED when
 * a target was clamped (flags may be NULL). */
int ah_arm_traj_step(const ah_arm_gains_t *g, ah_arm_traj_t *t, const double target[AH_NUM_JOINTS],
                     const double theta[AH_NUM_JOINTS], double dt, int *flags);

/* theta_ddot_cmd from the reference in s->traj and the measured joint state.
 * saturated != 0 freezes the integrator (anti-windup). */
int ah_arm_accel_cmd(const ah_arm_gains_t *g, ah_arm_state_t *s, const double theta[AH_NUM_JOINTS],
                     const double theta_dot[AH_NUM_JOINTS], double dt, int saturated,
                     double acc_cmd[AH_NUM_JOINTS]);

/* Goal currents [A] for joint torques tau[2] [N m] (friction compensation from the
 * reference velocity vel_ref[2] when enabled; vel_ref may be NULL). Sets
 * *flags |= AH_ARM_CURRENT_CLAMPED when a current was clamped (flags may be NULL). */
int ah_arm_current(const ah_vehicle_t *p, const ah_arm_gains_t *g, const double tau[AH_NUM_JOINTS],
                   const double *vel_ref, double current[AH_NUM_JOINTS], int *flags);

#ifdef __cplusplus
}
#endif
#endif /* AH_ARM_CTRL_H */
