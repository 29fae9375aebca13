/* ah_actuators.c — rotor, drag and servo models of ah_actuators.h. */
#include "aerohook/ah_actuators.h"

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

#include <math.h>

/* k_r at this battery voltage: the ESC drives the motor with a duty cycle, so the
 * speed per % throttle is proportional to the supply (ch. 7, "Battery voltage"). */
static int speed_gain(const ah_vehicle_t *p, double battery_v, double *k)
{
    if (!isfinite(battery_v)) return AH_ERR_NONFINITE;
    *k = p->k_r;
    if (battery_v > 0.0) {
        if (!(p->battery_nominal > 0.0)) return AH_ERR_RANGE;
        *k = p->k_r * battery_v / p->battery_nominal;
    }
    return AH_OK;
}

/* The checks both directions of eq 3.24 share, then the gain: in holds finite values
 * (throttles within 0..AH_THROTTLE_MAX when is_throttle). */
static int checked_gain(const ah_vehicle_t *p, const double *in, const double *out, int is_throttle,
                        double battery_v, double *k)
{
    int i;
    if (!p || !in || !out) return AH_ERR_ARG;
    if (!ah_all_finite(in, AH_NUM_ROTORS)) return AH_ERR_NONFINITE;
    for (i = 0; is_throttle && i < AH_NUM_ROTORS; ++i)
        if (in[i] < 0.0 || in[i] > (double)AH_THROTTLE_MAX) return AH_ERR_RANGE;
    return speed_gain(p, battery_v, k);
}

int ah_rotor_speed_cmd(const ah_vehicle_t *p, const double u[AH_NUM_ROTORS], double battery_v,
                       double w_cmd[AH_NUM_ROTORS])
{
    double k;
    int i, st = checked_gain(p, u, w_cmd, 1, battery_v, &k);
    if (st != AH_OK) return st;
    for (i = 0; i < AH_NUM_ROTORS; ++i) w_cmd[i] = k * u[i]; /* eq 3.24 */
    return AH_OK;
}

int ah_rotor_throttle_for_speed(const ah_vehicle_t *p, const double w[AH_NUM_ROTORS], double battery_v,
                                double u[AH_NUM_ROTORS])
{
    double k;
    int i, st = checked_gain(p, w, u, 0, battery_v, &k);
    if (st != AH_OK) return st;
    for (i = 0; i < AH_NUM_ROTORS; ++i) u[i] = w[i] / k;
    return AH_OK;
}

void ah_rotor_wrench(const ah_vehicle_t *p, const double w[AH_NUM_ROTORS], double f_B[3], double tau_B[3])
{
    double fz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
    int i;
    for (i = 0; i < AH_NUM_ROTORS; ++i) {
        const double *s = &p->rotor_pos[3 * i];
        double w2 = w[i] * w[i];
        double fi = p->k_t * w2;                 /* eqs 3.23, 3.25: f_i = [0, 0, k_t w^2] */
        fz += fi;                                /* eq 3.29 */
        tx += s[1] * fi;                         /* eq 3.28, s_i x f_i = [s_y f, -s_x f, 0] */
        ty += -(s[0] * fi);
        tz += -p->rotor_spin[i] * p->k_tau * w2; /* eq 3.27, sign per docs/conventions.md; eq 3.30 */
    }
    ah_v3_set(f_B, 0.0, 0.0, fz);
    ah_v3_set(tau_B, tx, ty, tz);
}

void ah_rotor_lag_rate(const ah_vehicle_t *p, const double w_cmd[AH_NUM_ROTORS], const double w[AH_NUM_ROTORS],
                       double w_dot[AH_NUM_ROTORS])
{
    int i;
    for (i = 0; i < AH_NUM_ROTORS; ++i)
        w_dot[i] = (p->rotor_lag > 0.0) ? (w_cmd[i] - w[i]) / p->rotor_lag : 0.0; /* eq 7.2 */
}

int ah_rotor_lag_step(const ah_vehicle_t *p, const double w_cmd[AH_NUM_ROTORS], double dt, double w[AH_NUM_ROTORS])
{
    int i;
    double decay;
    if (!p || !w_cmd || !w) return AH_ERR_ARG;
    if (!isfinite(dt) || !ah_all_finite(w_cmd, AH_NUM_ROTORS)) return AH_ERR_NONFINITE;
    if (dt < 0.0) return AH_ERR_RANGE;
    decay = (p->rotor_lag > 0.0) ? exp(-dt / p->rotor_lag) : 0.0;
    for (i = 0; i < AH_NUM_ROTORS; ++i) w[i] = w_cmd[i] + (w[i] - w_cmd[i]) * decay;
    return AH_OK;
}

void ah_drag_body_force(const ah_vehicle_t *p, const double q[4], const double v_W[3], double f_B[3])
{
    double f_W[3];
    int i;
    for (i = 0; i < 3; ++i) f_W[i] = -p->drag_linear[i] * v_W[i]; /* eq 7.1 */
    ah_quat_rotate_inv(q, f_W, f_B);
}

double ah_servo_torque(const ah_vehicle_t *p, double current, int deadband)
{
    double t;
    if (!deadband) return p->servo_km * current;       /* eq 3.39 */
    t = p->servo_km * fabs(current) + p->servo_iota;    /* eq 4.4 */
    if (!(t > 0.0)) return 0.0;                         /* eq 4.5 */
    return (current < 0.0) ? -t : t;
}

double ah_servo_current(const ah_vehicle_t *p, double tau, int deadband)
{
    double i;
    if (!deadband) return tau / p->servo_km;
    if (tau == 0.0) return 0.0;
    i = (fabs(tau) - p->servo_iota) / p->servo_km;
    return (tau < 0.0) ? -i : i;
}

double ah_joint_friction(const ah_vehicle_t *p, double theta_dot, double v_eps)
{
    double s;
    if (v_eps > 0.0) s = tanh(theta_dot / v_eps);
    else s = (theta_dot > 0.0) ? 1.0 : ((theta_dot < 0.0) ? -1.0 : 0.0);
    return -(p->joint_viscous * theta_dot + p->joint_coulomb * s);
}

double ah_joint_limit_torque(const ah_vehicle_t *p, int joint, double theta, double theta_dot, double stiffness,
                             double damping)
{
    double t;
    if (joint < 0 || joint >= AH_NUM_JOINTS) return 0.0;
    if (theta > p->joint_max[joint]) {
        t = -stiffness * (theta - p->joint_max[joint]) - damping * theta_dot;
        return (t < 0.0) ? t : 0.0;
    }
    if (theta < p->joint_min[joint]) {
        t = stiffness * (p->joint_min[joint] - theta) - damping * theta_dot;
        return (t > 0.0) ? t : 0.0;
    }
    return 0.0;
}
