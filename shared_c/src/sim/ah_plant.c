/* ah_plant.c — the plant right-hand side (actuators -> u_B -> ah_aba_md) and its
 * fixed-step integrators; see ah_plant.h for the quaternion treatment. */
#include "aerohook/ah_plant.h"

#include "ah_plant_internal.h"
#include "../flight/ah_dyn_kernels.h"
#include "../flight/ah_spatial.h"

#include "aerohook/ah_actuators.h"
#include "aerohook/ah_kinematics.h"
#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

#include <math.h>
#include <string.h>

void ah_plant_config_default(ah_plant_config_t *cfg)
{
    cfg->integrator = AH_PLANT_RK4;
    cfg->joint_input = AH_JOINT_TORQUE;
    cfg->servo_deadband = 1;
    cfg->rotor_lag = 1;
    cfg->battery_scaling = 0;
    cfg->rotor_forces = 1;
    cfg->drag = 1;
    cfg->joint_friction = 1;
    cfg->joint_limits = 1;
    cfg->friction_v_eps = 1.0;
    cfg->limit_stiffness = 20.0;
    cfg->limit_damping = 0.02;
    cfg->hook_force = 0;
}

void ah_plant_state_init(ah_plant_state_t *s, const double r_W[3], const double theta[2], double w0)
{
    int i;
    s->t = 0.0;
    for (i = 0; i < AH_NQ; ++i) s->xi[i] = 0.0;
    for (i = 0; i < AH_NV; ++i) s->nu[i] = 0.0;
    for (i = 0; i < 3; ++i) s->xi[i] = r_W[i];
    s->xi[3] = 1.0;
    s->xi[7] = theta[0];
    s->xi[8] = theta[1];
    for (i = 0; i < AH_NUM_ROTORS; ++i) s->rotor_w[i] = w0;
}

int ah_plant_check_input(const ah_plant_config_t *cfg, const ah_plant_input_t *in)
{
    int i;
    if (!ah_all_finite(in->throttle, AH_NUM_ROTORS) || !ah_all_finite(in->joint_cmd, AH_NUM_JOINTS) ||
        !ah_all_finite(in->f_ext_W, 3) || !ah_all_finite(in->tau_ext_W, 3) || !isfinite(in->battery_v))
        return AH_ERR_NONFINITE;
    for (i = 0; i < AH_NUM_ROTORS; ++i)
        if (in->throttle[i] < 0.0 || in->throttle[i] > (double)AH_THROTTLE_MAX) return AH_ERR_RANGE;
    if (cfg->hook_force && !ah_all_finite(in->f_hook_W, 3)) return AH_ERR_NONFINITE;
    if (cfg->battery_scaling && !(in->battery_v > 0.0)) return AH_ERR_RANGE;
    if (cfg->integrator != AH_PLANT_RK4 && cfg->integrator != AH_PLANT_SEMI_IMPLICIT) return AH_ERR_ARG;
    if (cfg->joint_input != AH_JOINT_TORQUE && cfg->joint_input != AH_JOINT_CURRENT) return AH_ERR_ARG;
    if (!isfinite(cfg->friction_v_eps) || !isfinite(cfg->limit_stiffness) || !isfinite(cfg->limit_damping))
        return AH_ERR_NONFINITE;
    if (cfg->limit_stiffness < 0.0 || cfg->limit_damping < 0.0) return AH_ERR_RANGE;
    return AH_OK;
}

/* Generalized force of a world-frame force f at the hook point: Q = J^T f over the
 * translational rows of the hook Jacobian (the power f . v_hook = Q . nu). Q's first
 * block is conjugate to v_W, i.e. a world force; u_B wants it in {B}. */
static int add_hook_force(const ah_vehicle_t *p, const double xi[AH_NQ], const double q[4],
                          const double f_W[3], double u_B[AH_NV])
{
    double J[48], Q[AH_NV], fb[3];
    int i, r, st;
    if (f_W[0] == 0.0 && f_W[1] == 0.0 && f_W[2] == 0.0) return AH_OK;
    st = ah_hook_jacobian_nu(p, xi, J);
    if (st != AH_OK) return st;
    for (i = 0; i < AH_NV; ++i) {
        Q[i] = 0.0;
        for (r = 0; r < 3; ++r) Q[i] += J[r * AH_NV + i] * f_W[r];
    }
    ah_quat_rotate_inv(q, Q, fb);
    for (i = 0; i < 3; ++i) u_B[i] += fb[i];
    for (i = 3; i < AH_NV; ++i) u_B[i] += Q[i];
    return AH_OK;
}

int ah_plant_hold(const ah_vehicle_t *p, const ah_plant_config_t *cfg, const ah_plant_input_t *in,
                  ah_plant_hold_t *h)
{
    int j, st = ah_rotor_speed_cmd(p, in->throttle, cfg->battery_scaling ? in->battery_v : 0.0, h->rotor_w_cmd);
    if (st != AH_OK) return st;
    for (j = 0; j < AH_NUM_JOINTS; ++j)
        h->tau_motor[j] = (cfg->joint_input == AH_JOINT_CURRENT)
                              ? ah_servo_torque(p, in->joint_cmd[j], cfg->servo_deadband)
                              : in->joint_cmd[j];
    return AH_OK;
}

/* ah_aba_md on the poses the caller has, without computing the poses again: the same
 * kernel and the same status. The inputs are checked only when the result is not
 * sound: every entry of nu and u_B reaches the output through sums and products
 * alone (no division by them), so a NaN or Inf among them leaves a NaN or Inf there. */
static int aba_at_pose(const ah_dyn_model_t *m, const ah_plant_pose_t *pose, const double nu[AH_NV],
                       const double u_B[AH_NV], double nu_dot[AH_NV])
{
    double out[AH_NV];
    const double piv = ah_lane_aba(m, pose->R, pose->Rj, nu, u_B, out);
    if (piv > 0.0 && ah_all_finite(out, AH_NV)) {
        memcpy(nu_dot, out, sizeof out);
        return AH_OK;
    }
    if (!ah_all_finite(nu, AH_NV) || !ah_all_finite(u_B, AH_NV)) return AH_ERR_NONFINITE;
    return piv > 0.0 ? AH_ERR_NONFINITE : AH_ERR_NOT_PD; /* !(piv > 0) also catches NaN */
}

/* Right-hand side on explicit arrays so the RK4 stages need no state struct; what the
 * held input fixes (h) is computed once per step. */
int ah_plant_rhs(const ah_vehicle_t *p, const ah_dyn_model_t *m, const ah_plant_config_t *cfg,
                 const ah_plant_input_t *in, const ah_plant_hold_t *h, const double xi[AH_NQ],
                 const double nu[AH_NV], const double rotor_w[AH_NUM_ROTORS], const ah_plant_pose_t *pose,
                 const double *tau_joint_add, ah_plant_eval_t *ev)
{
    double q[4] = {1.0, 0.0, 0.0, 0.0}, f[3], t[3], f_W[3];
    int j, st;
    if (!pose || (!tau_joint_add && cfg->hook_force)) { /* the quaternion rotates the forces */
        for (j = 0; j < 4; ++j) q[j] = xi[3 + j];
        st = ah_quat_normalize(q);
        if (st != AH_OK) return st;
    }
    for (j = 0; j < AH_NUM_ROTORS; ++j) ev->rotor_w_cmd[j] = h->rotor_w_cmd[j];
    if (cfg->rotor_lag && p->rotor_lag > 0.0) {
        ah_rotor_lag_rate(p, ev->rotor_w_cmd, rotor_w, ev->rotor_w_dot);
        if (cfg->rotor_forces) ah_rotor_wrench(p, rotor_w, f, t);
    } else {
        for (j = 0; j < AH_NUM_ROTORS; ++j) ev->rotor_w_dot[j] = 0.0;
        if (cfg->rotor_forces) ah_rotor_wrench(p, ev->rotor_w_cmd, f, t);
    }
    if (!cfg->rotor_forces)
        for (j = 0; j < 3; ++j) f[j] = t[j] = 0.0;
    /* the world-frame forces turned into {B} together: the drag (eq 7.1, nu[0..2] = v_W)
     * and the external force */
    for (j = 0; j < 3; ++j) f_W[j] = in->f_ext_W[j] - (cfg->drag ? p->drag_linear[j] * nu[j] : 0.0);
    if (pose) {
        ah_lane_tmulv(pose->R, f_W, ev->u_B);
        ah_lane_tmulv(pose->R, in->tau_ext_W, ev->u_B + 3);
    } else {
        ah_quat_rotate_inv(q, f_W, ev->u_B);
        ah_quat_rotate_inv(q, in->tau_ext_W, ev->u_B + 3);
    }
    for (j = 0; j < 3; ++j) {
        ev->u_B[j] += f[j];
        ev->u_B[3 + j] += t[j];
    }
    for (j = 0; j < AH_NUM_JOINTS; ++j) ev->u_B[6 + j] = tau_joint_add ? tau_joint_add[j] : 0.0;
    if (!tau_joint_add && cfg->hook_force) {
        st = add_hook_force(p, xi, q, in->f_hook_W, ev->u_B);
        if (st != AH_OK) return st;
    }
    for (j = 0; j < AH_NUM_JOINTS; ++j) {
        double th = xi[7 + j], thd = nu[6 + j];
        ev->tau_motor[j] = h->tau_motor[j];
        ev->tau_friction[j] = cfg->joint_friction ? ah_joint_friction(p, thd, cfg->friction_v_eps) : 0.0;
        ev->tau_limit[j] = cfg->joint_limits
                               ? ah_joint_limit_torque(p, j, th, thd, cfg->limit_stiffness, cfg->limit_damping)
                               : 0.0;
        ev->u_B[6 + j] += ev->tau_motor[j] + ev->tau_friction[j] + ev->tau_limit[j];
    }
    return pose ? aba_at_pose(m, pose, nu, ev->u_B, ev->nu_dot) : ah_aba_md(m, xi, nu, ev->u_B, ev->nu_dot);
}

int ah_plant_eval(const ah_vehicle_t *p, const ah_dyn_model_t *m, const ah_plant_config_t *cfg,
                  const ah_plant_input_t *in, const ah_plant_state_t *s, ah_plant_eval_t *ev)
{
    ah_plant_eval_t tmp;
    ah_plant_hold_t h;
    int st;
    if (!p || !m || !cfg || !in || !s || !ev) return AH_ERR_ARG;
    st = ah_plant_check_input(cfg, in);
    if (st != AH_OK) return st;
    if (!ah_all_finite(s->xi, AH_NQ) || !ah_all_finite(s->nu, AH_NV) || !ah_all_finite(s->rotor_w, AH_NUM_ROTORS))
        return AH_ERR_NONFINITE;
    st = ah_plant_hold(p, cfg, in, &h);
    if (st != AH_OK) return st;
    st = ah_plant_rhs(p, m, cfg, in, &h, s->xi, s->nu, s->rotor_w, NULL, NULL, &tmp);
    if (st == AH_OK) *ev = tmp;
    return st;
}

/* x = [xi, nu, w] -> x_dot */
void ah_plant_xi_nu_deriv(const double *x, const double nu_dot[AH_NV], double *xd)
{
    double w4[4];
    int j;
    for (j = 0; j < 3; ++j) xd[j] = x[AH_NQ + j];               /* r_dot = v_W */
    w4[0] = 0.0;
    for (j = 0; j < 3; ++j) w4[1 + j] = x[AH_NQ + 3 + j];
    ah_quat_mul(x + 3, w4, xd + 3);                             /* eq 3.15 */
    for (j = 0; j < 4; ++j) xd[3 + j] *= 0.5;
    xd[7] = x[AH_NQ + 6];
    xd[8] = x[AH_NQ + 7];
    for (j = 0; j < AH_NV; ++j) xd[AH_NQ + j] = nu_dot[j];
}

static int deriv(const ah_vehicle_t *p, const ah_dyn_model_t *m, const ah_plant_config_t *cfg,
                 const ah_plant_input_t *in, const ah_plant_hold_t *h, const double x[AH_PLANT_NX],
                 double xd[AH_PLANT_NX])
{
    ah_plant_eval_t ev;
    int j, st = ah_plant_rhs(p, m, cfg, in, h, x, x + AH_NQ, x + AH_NQ + AH_NV, NULL, NULL, &ev);
    if (st != AH_OK) return st;
    ah_plant_xi_nu_deriv(x, ev.nu_dot, xd);
    for (j = 0; j < AH_NUM_ROTORS; ++j) xd[AH_NQ + AH_NV + j] = ev.rotor_w_dot[j];
    return AH_OK;
}

static void pack(const ah_plant_state_t *s, double x[AH_PLANT_NX])
{
    int j;
    for (j = 0; j < AH_NQ; ++j) x[j] = s->xi[j];
    for (j = 0; j < AH_NV; ++j) x[AH_NQ + j] = s->nu[j];
    for (j = 0; j < AH_NUM_ROTORS; ++j) x[AH_NQ + AH_NV + j] = s->rotor_w[j];
}

static int step_rk4(const ah_vehicle_t *p, const ah_dyn_model_t *m, const ah_plant_config_t *cfg,
                    const ah_plant_input_t *in, const ah_plant_hold_t *h, double dt, const double x0[AH_PLANT_NX], double x1[AH_PLANT_NX])
{
    double k1[AH_PLANT_NX], k2[AH_PLANT_NX], k3[AH_PLANT_NX], k4[AH_PLANT_NX], xs[AH_PLANT_NX];
    int j, st;
    st = deriv(p, m, cfg, in, h, x0, k1);
    if (st != AH_OK) return st;
    for (j = 0; j < AH_PLANT_NX; ++j) xs[j] = x0[j] + 0.5 * dt * k1[j];
    st = deriv(p, m, cfg, in, h, xs, k2);
    if (st != AH_OK) return st;
    for (j = 0; j < AH_PLANT_NX; ++j) xs[j] = x0[j] + 0.5 * dt * k2[j];
    st = deriv(p, m, cfg, in, h, xs, k3);
    if (st != AH_OK) return st;
    for (j = 0; j < AH_PLANT_NX; ++j) xs[j] = x0[j] + dt * k3[j];
    st = deriv(p, m, cfg, in, h, xs, k4);
    if (st != AH_OK) return st;
    for (j = 0; j < AH_PLANT_NX; ++j) x1[j] = x0[j] + dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    return ah_quat_normalize(x1 + 3);
}

static int step_semi_implicit(const ah_vehicle_t *p, const ah_dyn_model_t *m, const ah_plant_config_t *cfg,
                              const ah_plant_input_t *in, const ah_plant_hold_t *h, double dt, const double x0[AH_PLANT_NX],
                              double x1[AH_PLANT_NX])
{
    ah_plant_eval_t ev;
    double *nu1 = x1 + AH_NQ, *w1 = x1 + AH_NQ + AH_NV;
    int j, st = ah_plant_rhs(p, m, cfg, in, h, x0, x0 + AH_NQ, x0 + AH_NQ + AH_NV, NULL, NULL, &ev);
    if (st != AH_OK) return st;
    for (j = 0; j < AH_NV; ++j) nu1[j] = x0[AH_NQ + j] + dt * ev.nu_dot[j];
    for (j = 0; j < 3; ++j) x1[j] = x0[j] + dt * nu1[j];
    ah_quat_propagate(x0 + 3, nu1 + 3, dt, x1 + 3); /* eq 3.16, exact for constant omega */
    x1[7] = x0[7] + dt * nu1[6];
    x1[8] = x0[8] + dt * nu1[7];
    for (j = 0; j < AH_NUM_ROTORS; ++j) w1[j] = x0[AH_NQ + AH_NV + j];
    if (cfg->rotor_lag) return ah_rotor_lag_step(p, ev.rotor_w_cmd, dt, w1);
    for (j = 0; j < AH_NUM_ROTORS; ++j) w1[j] = ev.rotor_w_cmd[j];
    return AH_OK;
}

int ah_plant_step(const ah_vehicle_t *p, const ah_dyn_model_t *m, const ah_plant_config_t *cfg,
                  const ah_plant_input_t *in, double dt, ah_plant_state_t *s)
{
    double x0[AH_PLANT_NX], x1[AH_PLANT_NX];
    ah_plant_hold_t h;
    int j, st;
    if (!p || !m || !cfg || !in || !s) return AH_ERR_ARG;
    if (!isfinite(dt)) return AH_ERR_NONFINITE;
    if (!(dt > 0.0)) return AH_ERR_RANGE;
    st = ah_plant_check_input(cfg, in);
    if (st != AH_OK) return st;
    pack(s, x0);
    if (!ah_all_finite(x0, AH_PLANT_NX) || !isfinite(s->t)) return AH_ERR_NONFINITE;
    st = ah_plant_hold(p, cfg, in, &h);
    if (st != AH_OK) return st;
    if (!(cfg->rotor_lag && p->rotor_lag > 0.0))
        for (j = 0; j < AH_NUM_ROTORS; ++j) x0[AH_NQ + AH_NV + j] = h.rotor_w_cmd[j]; /* instantaneous rotors */
    st = (cfg->integrator == AH_PLANT_RK4) ? step_rk4(p, m, cfg, in, &h, dt, x0, x1)
                                           : step_semi_implicit(p, m, cfg, in, &h, dt, x0, x1);
    if (st != AH_OK) return st;
    if (!ah_all_finite(x1, AH_PLANT_NX)) return AH_ERR_NONFINITE;
    for (j = 0; j < AH_NQ; ++j) s->xi[j] = x1[j];
    for (j = 0; j < AH_NV; ++j) s->nu[j] = x1[AH_NQ + j];
    for (j = 0; j < AH_NUM_ROTORS; ++j) s->rotor_w[j] = x1[AH_NQ + AH_NV + j];
    s->t += dt;
    return AH_OK;
}

int ah_plant_run(const ah_vehicle_t *p, const ah_dyn_model_t *m, const ah_plant_config_t *cfg,
                 const ah_plant_input_t *in, double dt, long n, ah_plant_state_t *s)
{
    long k;
    if (n < 0) return AH_ERR_RANGE;
    for (k = 0; k < n; ++k) {
        int st = ah_plant_step(p, m, cfg, in, dt, s);
        if (st != AH_OK) return st;
    }
    return AH_OK;
}
