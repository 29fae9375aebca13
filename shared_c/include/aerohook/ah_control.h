/* ah_control.h — cascaded flight control on SO(3): position -> velocity ->
 * acceleration -> (thrust, attitude setpoint) -> body rate -> body torque.
 *
 * Attitude errors are quaternion errors (no Euler angles, so no singularity;
 * thesis section 3.1.2 explains why Euler angles were avoided). All state lives in
 * ah_ctrl_state_t owned by the caller; gains in ah_ctrl_gains_t (parameters). */
#ifndef AH_CONTROL_H
#define AH_CONTROL_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_params.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double mass;             /* total mass the thrust carries [kg] */
    double inertia[9];       /* inertia about the base CoM, {B} [kg m^2] */
    double gravity;          /* [m/s^2] */
    double att_p[3];         /* attitude error [rad] -> rate setpoint [rad/s] */
    double rate_p[3];        /* rate error -> angular acceleration [1/s] */
    double rate_i[3];        /* integral of the rate error [1/s^2] */
    double rate_d[3];        /* rate error derivative (on measurement) [-] */
    double rate_i_limit[3];  /* integrator clamp, as angular acceleration [rad/s^2] */
    double rate_max[3];      /* rate setpoint clamp [rad/s] */
    double pos_p[3];         /* position error -> velocity setpoint [1/s] */
    double vel_p[3];         /* velocity error -> acceleration [1/s] */
    double vel_i[3];         /* integral of the velocity error [1/s^2] */
    double vel_i_limit[3];   /* integrator clamp, as acceleration [m/s^2] */
    double vel_max_xy, vel_max_z;  /* velocity setpoint clamps [m/s] */
    double acc_max_xy;       /* horizontal acceleration clamp [m/s^2] */
    double tilt_max;         /* largest thrust tilt from vertical [rad] */
    double thrust_min, thrust_max; /* collective thrust range [N] */
} ah_ctrl_gains_t;

typedef struct {
    double rate_int[3];      /* rate-loop integrator [rad/s^2] */
    double vel_int[3];       /* velocity-loop integrator [m/s^2] */
    double omega_prev[3];    /* last measured rate for the D term */
    int have_prev;
} ah_ctrl_state_t;

typedef struct {
    double p[3], v[3], a[3]; /* setpoint position, velocity and acceleration feed-forward, {W} */
    double yaw;              /* heading of x_B projected on the ground, from +x_W [rad] */
} ah_ctrl_pos_setpoint_t;

/* Defaults for the vehicle: mass and inertia from p (arm hanging), gains that give
 * ~0.15 s attitude and ~1 s position response on the default UAM. */
int ah_ctrl_default_gains(const ah_vehicle_t *p, ah_ctrl_gains_t *g);
void ah_ctrl_reset(ah_ctrl_state_t *s);

/* Position loop: world position/velocity and attitude in, collective thrust [N]
 * and attitude setpoint q_des out. saturated != 0 freezes the integrator
 * (anti-windup feedback from the allocation). */
int ah_ctrl_position(const ah_ctrl_gains_t *g, ah_ctrl_state_t *s, const ah_ctrl_pos_setpoint_t *sp,
                     const double p_W[3], const double v_W[3], const double q[4], double dt, int saturated,
                     double *thrust, double q_des[4]);

/* Attitude + rate loop: body torque [N m] that drives q to q_des, with body-rate
 * feed-forward omega_ff (may be NULL) and the gyroscopic term omega x J omega. */
int ah_ctrl_attitude(const ah_ctrl_gains_t *g, ah_ctrl_state_t *s, const double q[4], const double q_des[4],
                     const double omega_B[3], const double *omega_ff, double dt, int saturated, double tau_B[3]);

/* ah_ctrl_position with two additions for the manipulator-aware controller
 * (ah_uam_ctrl.h): f_extra_W (may be NULL) is a world force [N] the rotors must
 * produce on top of mass (a - g_W), e.g. the arm's share from the inverse dynamics;
 * it enters before the tilt limit so q_des points the thrust where the whole
 * vehicle needs it. acc_W (may be NULL) returns the base acceleration the clamped
 * command asks for: (f - f_extra_W) / mass + g_W. */
int ah_ctrl_position_ex(const ah_ctrl_gains_t *g, ah_ctrl_state_t *s, const ah_ctrl_pos_setpoint_t *sp,
                        const double p_W[3], const double v_W[3], const double q[4], double dt, int saturated,
                        const double *f_extra_W, double *thrust, double q_des[4], double *acc_W);

/* The attitude + rate loop up to the desired body angular acceleration alpha_B
 * [rad/s^2] (ah_ctrl_attitude is J alpha_B + omega x J omega of it); the
 * manipulator-aware controller turns alpha_B into torque with the inverse dynamics. */
int ah_ctrl_rate_accel(const ah_ctrl_gains_t *g, ah_ctrl_state_t *s, const double q[4], const double q_des[4],
                       const double omega_B[3], const double *omega_ff, double dt, int saturated,
                       double alpha_B[3]);

/* Attitude error rotation vector of q_des relative to q, in {B}, shortest way. */
void ah_ctrl_attitude_error(const double q[4], const double q_des[4], double err_B[3]);

#ifdef __cplusplus
}
#endif
#endif /* AH_CONTROL_H */
