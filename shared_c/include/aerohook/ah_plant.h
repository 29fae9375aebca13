/* ah_plant.h — the simulated UAM plant: rigid-body dynamics (ah_aba) driven by the
 * actuator models of ah_actuators.h, integrated with a fixed step.
 *
 * State s = [xi (9), nu (8), rotor speeds w (4)] (layouts of docs/conventions.md). One call
 * ah_plant_step() advances it by dt for inputs held constant over the step
 * (zero-order hold, as a flight controller's outputs are).
 *
 * Integrators:
 *  AH_PLANT_RK4  classical 4-stage Runge-Kutta on the whole state. The quaternion
 *                is integrated as q_dot = 1/2 q (x) [0, omega_B] (eq 3.15) like any
 *                other state (each stage's q is only used through ah_aba, which
 *                normalizes it), then the result is renormalized: the projection
 *                back onto |q| = 1 changes q by O(dt^5) per step, below RK4's own
 *                local error, and removes the slow drift of |q|.
 *  AH_PLANT_SEMI_IMPLICIT  symplectic (semi-implicit) Euler, one dynamics call:
 *                nu += dt nu_dot(s); then r += dt v_W, q <- q (x) dq(omega_B dt)
 *                (the exact Lie-group step of eq 3.16, ah_quat_propagate),
 *                theta += dt theta_dot with the NEW velocities; rotor speeds take
 *                the exact exponential step of eq 7.2.
 *
 * Forces in u_B (all at the base CoM or at the joints):
 *  rotors (eqs 3.23-3.30 with the lag of eq 7.2), linear drag (eq 7.1), joint
 *  torque from current (eqs 3.39/4.4/4.5) or a direct torque, joint friction, joint
 *  limits, and an optional external world-frame force and torque on the base
 *  (wind, contact, payload) rotated into {B}; with config.hook_force also a
 *  world-frame force at the hook point (Q = J_hook^T f, J_hook the translational
 *  rows of ah_hook_jacobian_nu; its v_W block is rotated into {B} like f_ext_W). */
#ifndef AH_PLANT_H
#define AH_PLANT_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_params.h"
#include "aerohook/ah_dynamics.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AH_PLANT_NX 21 /* xi (9) + nu (8) + rotor speeds (4) */

#define AH_PLANT_RK4 0
#define AH_PLANT_SEMI_IMPLICIT 1

#define AH_JOINT_TORQUE 0  /* joint_cmd is a motor torque [N m] */
#define AH_JOINT_CURRENT 1 /* joint_cmd is a Dynamixel goal current [A] (eq 3.39 / 4.5) */

typedef struct {
    int integrator;        /* AH_PLANT_RK4 or AH_PLANT_SEMI_IMPLICIT */
    int joint_input;       /* AH_JOINT_TORQUE or AH_JOINT_CURRENT */
    int servo_deadband;    /* 1: eq 4.5 deadband on current input, 0: eq 3.39 */
    int rotor_lag;         /* 1: first-order lag (eq 7.2), 0: rotors follow instantly */
    int battery_scaling;   /* 1: k_r scaled by battery_v / battery_nominal */
    int rotor_forces;      /* 0 switches the rotors off (free-floating checks) */
    int drag;              /* 1: linear body drag (eq 7.1) */
    int joint_friction;    /* 1: viscous + smoothed Coulomb friction */
    int joint_limits;      /* 1: spring-damper stops at joint_min / joint_max */
    double friction_v_eps; /* tanh smoothing speed of the Coulomb term [rad/s] */
    double limit_stiffness;/* [N m/rad] */
    double limit_damping;  /* [N m s/rad] */
    int hook_force;        /* 1: apply ah_plant_input_t.f_hook_W at the hook point (0 by default:
                              callers that predate the field never read it) */
} ah_plant_config_t;

typedef struct {
    double t;                     /* [s] */
    double xi[AH_NQ];             /* [r_W, q_wxyz, theta] */
    double nu[AH_NV];             /* [v_W, omega_B, theta_dot] */
    double rotor_w[AH_NUM_ROTORS];/* rotor speeds [rad/s] */
} ah_plant_state_t;

typedef struct {
    double throttle[AH_NUM_ROTORS]; /* [%] in [0, 100] (eq 3.24) */
    double joint_cmd[AH_NUM_JOINTS];/* [A] or [N m] per config.joint_input */
    double battery_v;               /* [V]; read only with battery_scaling */
    double f_ext_W[3];              /* external force on the base CoM, {W} [N] */
    double tau_ext_W[3];            /* external torque on the base, {W} [N m] */
    double f_hook_W[3];             /* external force at the hook point, {W} [N] (ground, payload);
                                       read only with config.hook_force, mapped into u_B by the
                                       transpose of the hook Jacobian (virtual work) */
} ah_plant_input_t;

/* Everything the right-hand side computed at one state (for logs and plots). */
typedef struct {
    double u_B[AH_NV];            /* total body inputs handed to ah_aba */
    double nu_dot[AH_NV];         /* [a_W, omega_dot_B, theta_ddot] */
    double rotor_w_dot[AH_NUM_ROTORS];
    double rotor_w_cmd[AH_NUM_ROTORS];
    double tau_motor[AH_NUM_JOINTS];    /* servo torque before friction / limits */
    double tau_friction[AH_NUM_JOINTS];
    double tau_limit[AH_NUM_JOINTS];
} ah_plant_eval_t;

/* Everything on: RK4, torque input, deadband on, lag on, no battery scaling,
 * rotors, drag, friction, limits; friction_v_eps = 1 rad/s, limit_stiffness =
 * 20 N m/rad, limit_damping = 0.02 N m s/rad. Why: the stiffest mode of the plant
 * is joint 1 with the arm hanging (inertia about its axis ~2.6e-5 kg m^2). Its
 * total damping b + c / v_eps + d = 0.01 + 0.02 + 0.02 N m s/rad gives a decay rate
 * of ~1900 1/s and the stop a natural frequency of ~880 rad/s: inside RK4's
 * stability region (|lambda dt| < 2.78) for dt <= 1 ms and about critically damped
 * at the stop (penetration ~0.005 rad at 0.1 N m). Larger damping or a smaller
 * v_eps make RK4 at 1 kHz unstable there (it then sticks at spurious fixed points);
 * smaller dt allows them. Below v_eps the Coulomb term fades linearly to zero. */
void ah_plant_config_default(ah_plant_config_t *cfg);

/* A state at rest: r_W, identity attitude, joint angles theta, zero velocities,
 * rotor speeds w0 for every rotor. */
void ah_plant_state_init(ah_plant_state_t *s, const double r_W[3], const double theta[2], double w0);

/* Right-hand side at state s: fills ev (u_B, nu_dot, rotor rates, ...). The
 * dynamics model comes precomputed (ah_dyn_model_from_vehicle). */
int ah_plant_eval(const ah_vehicle_t *p, const ah_dyn_model_t *m, const ah_plant_config_t *cfg,
                  const ah_plant_input_t *in, const ah_plant_state_t *s, ah_plant_eval_t *ev);

/* The xi and nu part of the state derivative, x = [xi, nu, ...] -> xd: r_dot = v_W,
 * q_dot = q (x) [0, omega_B] / 2 (eq 3.15), theta_dot, and nu_dot as evaluated; the
 * entries after xi and nu are the caller's. */
void ah_plant_xi_nu_deriv(const double *x, const double nu_dot[AH_NV], double *xd);

/* Advance s by dt > 0 with inputs held. AH_ERR_NONFINITE / AH_ERR_RANGE / AH_ERR_ARG
 * for bad inputs (NaN, throttle outside [0, 100], dt <= 0, unknown integrator) and
 * for a step whose result is not finite; s is left unchanged on any failure. */
int ah_plant_step(const ah_vehicle_t *p, const ah_dyn_model_t *m, const ah_plant_config_t *cfg,
                  const ah_plant_input_t *in, double dt, ah_plant_state_t *s);

/* n consecutive ah_plant_step calls with the same input (the simulator's inner loop
 * and the benchmark's C timing loop). Stops at the first failure, leaving s at the
 * last good state; returns AH_OK or that failure. */
int ah_plant_run(const ah_vehicle_t *p, const ah_dyn_model_t *m, const ah_plant_config_t *cfg,
                 const ah_plant_input_t *in, double dt, long n, ah_plant_state_t *s);

#ifdef __cplusplus
}
#endif
#endif /* AH_PLANT_H */
