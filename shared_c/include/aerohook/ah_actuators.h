/* ah_actuators.h — actuator models and unmodelled effects mapped into the body
 * inputs u_B = [f_t (3, {B}, at the base CoM), tau_t (3, {B}), tau_J (2)] (docs/conventions.md).
 *
 * Rotors (eqs 3.23-3.30): throttle u [%] -> speed w = k_r u (eq 3.24, optionally
 * scaled by battery voltage V / V_nominal), thrust k_t w^2 along +z_B at s_i
 * (asymmetric positions from ah_vehicle_t), yaw drag torque -d_i k_tau w^2 about
 * +z_B (d_i = +1 CCW), first-order lag w_dot = (w_cmd - w) / T (eq 7.2).
 * Body drag (eq 7.1, docs/conventions.md): f_d = -A v_W, applied at the base CoM.
 * Servos: torque from current with the deadband model (eqs 3.39, 4.4, 4.5), joint
 * viscous + Coulomb friction and joint limits (spring-damper). Pure functions of
 * their arguments; nothing allocates, nothing keeps state. */
#ifndef AH_ACTUATORS_H
#define AH_ACTUATORS_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_params.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AH_THROTTLE_MAX 100 /* throttle range is [0, AH_THROTTLE_MAX] % (eq 3.24) */

/* ---- rotors ---- */

/* Commanded rotor speeds [rad/s] for throttles u[4] in [0, 100] % (eq 3.24).
 * battery_v > 0 scales k_r by battery_v / battery_nominal (the motor speed is
 * proportional to its voltage, ch. 7); pass battery_v <= 0 for no scaling.
 * AH_ERR_NONFINITE for NaN/Inf, AH_ERR_RANGE for a throttle outside [0, 100];
 * w_cmd is untouched on failure. */
int ah_rotor_speed_cmd(const ah_vehicle_t *p, const double u[AH_NUM_ROTORS], double battery_v,
                       double w_cmd[AH_NUM_ROTORS]);
/* Throttles [%] that command rotor speeds w[4] (inverse of ah_rotor_speed_cmd,
 * same battery_v rule). Not clamped: the caller decides what saturation means. */
int ah_rotor_throttle_for_speed(const ah_vehicle_t *p, const double w[AH_NUM_ROTORS], double battery_v,
                                double u[AH_NUM_ROTORS]);
/* Total rotor force f_t and torque tau_t about the base CoM, both in {B}, for
 * rotor speeds w[4] [rad/s] (eqs 3.23, 3.25, 3.27-3.30; the rotor-inertia term
 * J_r w_dot of eq 3.26 is neglected as the thesis does). */
void ah_rotor_wrench(const ah_vehicle_t *p, const double w[AH_NUM_ROTORS], double f_B[3], double tau_B[3]);
/* First-order rotor lag (eq 7.2): w_dot = (w_cmd - w) / T; with T == 0 the rotor
 * follows instantly and w_dot is 0 (the caller sets w = w_cmd). */
void ah_rotor_lag_rate(const ah_vehicle_t *p, const double w_cmd[AH_NUM_ROTORS], const double w[AH_NUM_ROTORS],
                       double w_dot[AH_NUM_ROTORS]);
/* Exact discrete step of the lag over dt for a constant command:
 * w <- w_cmd + (w - w_cmd) exp(-dt / T). dt >= 0. */
int ah_rotor_lag_step(const ah_vehicle_t *p, const double w_cmd[AH_NUM_ROTORS], double dt, double w[AH_NUM_ROTORS]);

/* ---- body drag ---- */

/* Linear drag of eq 7.1 (docs/conventions.md: f_d = -A v_W, A = diag(drag_linear)), rotated
 * into {B} with q (body -> world) so it can be added to u_B's f_t. */
void ah_drag_body_force(const ah_vehicle_t *p, const double q[4], const double v_W[3], double f_B[3]);

/* ---- Dynamixel servos ---- */

/* Motor torque [N m] for armature current i_a [A]. deadband == 0: tau = k_m i_a
 * (eq 3.39). deadband != 0: eq 4.5, tau = k_m i_a + iota when that is > 0, else
 * 0, for i_a >= 0, and its mirror image -(k_m |i_a| + iota)^+ for i_a < 0 (the
 * servo is symmetric; eq 4.5 is written for the positive branch). */
double ah_servo_torque(const ah_vehicle_t *p, double current, int deadband);
/* Current [A] that gives torque tau [N m] through the same model: the inverse
 * map a controller applies after computing a desired torque (end of 4.3). With
 * the deadband, tau == 0 gives 0 and |tau| > 0 gives (|tau| - iota) / k_m with
 * tau's sign. */
double ah_servo_current(const ah_vehicle_t *p, double tau, int deadband);
/* Joint friction torque [N m], opposing the motion:
 * -(b theta_dot + c tanh(theta_dot / v_eps)).
 * The Coulomb sign is smoothed by tanh over v_eps [rad/s] so the right-hand side
 * stays Lipschitz for RK4; its slope at rest is b + c / v_eps, which with the
 * joint inertia I sets a decay rate (b + c / v_eps) / I that a fixed-step
 * integrator must resolve (see ah_plant_config_default()). v_eps <= 0 gives the
 * exact (discontinuous) sign. */
double ah_joint_friction(const ah_vehicle_t *p, double theta_dot, double v_eps);
/* Joint-limit torque [N m] of a one-sided spring-damper outside
 * [joint_min[j], joint_max[j]]: -k e - d e_dot with e the penetration, and never
 * pulling the joint into the stop (the damper only pushes out). 0 inside. */
double ah_joint_limit_torque(const ah_vehicle_t *p, int joint, double theta, double theta_dot, double stiffness,
                             double damping);

#ifdef __cplusplus
}
#endif
#endif /* AH_ACTUATORS_H */
