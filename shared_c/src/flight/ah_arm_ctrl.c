/* ah_arm_ctrl.c — joint trajectory, PD + I and current output (see ah_arm_ctrl.h). */
#include "aerohook/ah_arm_ctrl.h"
#include "aerohook/ah_control_defaults.h"

#include <math.h>

#include "aerohook/ah_actuators.h"
#include "aerohook/ah_dynamics.h"
#include "aerohook/ah_math.h"

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

int ah_arm_default_gains(const ah_vehicle_t *p, ah_arm_gains_t *g)
{
    double xi[AH_NQ] = {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0}, M[AH_NV * AH_NV];
    int j, st;
    if (!p || !g) return AH_ERR_ARG;
    if (ah_vehicle_check(p) != AH_OK) return AH_ERR_RANGE;
    /* joint-space inertia (diagonal of the mass matrix) with the arm hanging */
    st = ah_mass_matrix(p, xi, M);
    if (st != AH_OK) return st;
    for (j = 0; j < AH_NUM_JOINTS; ++j) {
        /* error dynamics s^3 + kd s^2 + kp s + ki: a double pole at 25 rad/s plus a
         * slow integrator (ki << kd kp keeps it stable); kd dt = 0.1 at 500 Hz */
        g->kp[j] = AH_ARM_KP; /* the JNT_* tunables of params.toml */
        g->kd[j] = AH_ARM_KD;
        g->ki[j] = AH_ARM_KI;
        g->i_limit[j] = 100.0;
        g->vel_max[j] = AH_ARM_VEL_MAX;
        g->acc_max[j] = AH_ARM_ACC_MAX;
        g->joint_min[j] = p->joint_min[j];
        g->joint_max[j] = p->joint_max[j];
        g->inertia_nom[j] = M[(6 + j) * AH_NV + 6 + j];
        g->current_max[j] = 1.0;
    }
    g->limit_margin = 0.1;
    g->friction_v_eps = 1.0;
    g->friction_comp = 1;
    g->deadband = 1;
    return AH_OK;
}

void ah_arm_reset(ah_arm_state_t *s)
{
    int j;
    for (j = 0; j < AH_NUM_JOINTS; ++j) s->traj.pos[j] = s->traj.vel[j] = s->traj.acc[j] = s->integ[j] = 0.0;
    s->traj.initialized = 0;
}

int ah_arm_clamp_target(const ah_arm_gains_t *g, int joint, double target, double *clamped)
{
    double lo, hi;
    if (!g || !clamped || joint < 0 || joint >= AH_NUM_JOINTS) return AH_ERR_ARG;
    if (!isfinite(target)) return AH_ERR_NONFINITE;
    lo = g->joint_min[joint] + g->limit_margin;
    hi = g->joint_max[joint] - g->limit_margin;
    if (lo > hi) lo = hi = 0.5 * (g->joint_min[joint] + g->joint_max[joint]);
    *clamped = clampd(target, lo, hi);
    return *clamped != target;
}

int ah_arm_traj_step(const ah_arm_gains_t *g, ah_arm_traj_t *t, const double target[AH_NUM_JOINTS],
                     const double theta[AH_NUM_JOINTS], double dt, int *flags)
{
    double goal[AH_NUM_JOINTS];
    int j;
    if (!g || !t || !target || !theta || !(dt > 0.0)) return AH_ERR_ARG;
    if (!ah_all_finite(target, AH_NUM_JOINTS) || !ah_all_finite(theta, AH_NUM_JOINTS)) return AH_ERR_NONFINITE;
    for (j = 0; j < AH_NUM_JOINTS; ++j)
        if (!(g->acc_max[j] > 0.0) || !(g->vel_max[j] > 0.0)) return AH_ERR_RANGE;
    for (j = 0; j < AH_NUM_JOINTS; ++j) {
        int moved = ah_arm_clamp_target(g, j, target[j], &goal[j]);
        if (moved > 0 && flags) *flags |= AH_ARM_TARGET_CLAMPED;
    }
    if (!t->initialized) {
        for (j = 0; j < AH_NUM_JOINTS; ++j) {
            double lo = g->joint_min[j], hi = g->joint_max[j];
            t->pos[j] = clampd(theta[j], lo, hi);
            t->vel[j] = t->acc[j] = 0.0;
        }
        t->initialized = 1;
    }
    for (j = 0; j < AH_NUM_JOINTS; ++j) {
        /* trapezoidal profile, online and exact for the discrete steps: the position
         * advances by the mean velocity (v + v') dt / 2, and v' is the fastest speed
         * from which braking at a_max still stops at the goal AFTER this step's move:
         *   v'^2 / (2 a) <= |e| - (v + v') dt / 2
         * (braking in steps of a dt covers exactly v'^2 / (2 a) for the trapezoidal
         * position update), capped at v_max and reached with |v' - v| <= a dt. */
        double a = g->acc_max[j], vmax = g->vel_max[j], e = goal[j] - t->pos[j], v = t->vel[j];
        double sgn = e < 0.0 ? -1.0 : 1.0, ae = fabs(e), vs = sgn * v, room, v_new, step_lim, lo;
        room = ae - 0.5 * vs * dt;
        v_new = room > 0.0 ? sqrt(0.25 * a * a * dt * dt + 2.0 * a * room) - 0.5 * a * dt : 0.0;
        if (v_new > vmax) v_new = vmax;
        lo = vs - a * dt;
        v_new = clampd(v_new, lo, vs + a * dt);
        /* the last, partial braking step: if the goal is reachable within the
         * acceleration limit, land on it and stop there (the velocity jump to 0 is
         * below a dt / 4); if not (the target jumped inside the braking distance)
         * keep braking at a_max, pass it and come back */
        step_lim = 2.0 * ae / dt - vs;
        if (v_new >= step_lim && step_lim >= lo) {
            t->acc[j] = sgn * (step_lim - vs) / dt;
            t->pos[j] = goal[j];
            t->vel[j] = 0.0;
            continue;
        }
        t->pos[j] += sgn * 0.5 * (vs + v_new) * dt;
        t->vel[j] = sgn * v_new;
        t->acc[j] = (t->vel[j] - v) / dt;
    }
    return AH_OK;
}

int ah_arm_accel_cmd(const ah_arm_gains_t *g, ah_arm_state_t *s, const double theta[AH_NUM_JOINTS],
                     const double theta_dot[AH_NUM_JOINTS], double dt, int saturated,
                     double acc_cmd[AH_NUM_JOINTS])
{
    int j;
    if (!g || !s || !theta || !theta_dot || !acc_cmd || !(dt > 0.0)) return AH_ERR_ARG;
    if (!ah_all_finite(theta, AH_NUM_JOINTS) || !ah_all_finite(theta_dot, AH_NUM_JOINTS)) return AH_ERR_NONFINITE;
    for (j = 0; j < AH_NUM_JOINTS; ++j) {
        double e = s->traj.pos[j] - theta[j], ed = s->traj.vel[j] - theta_dot[j];
        if (!saturated) s->integ[j] = clampd(s->integ[j] + g->ki[j] * e * dt, -g->i_limit[j], g->i_limit[j]);
        acc_cmd[j] = s->traj.acc[j] + g->kp[j] * e + g->kd[j] * ed + s->integ[j];
    }
    return AH_OK;
}

int ah_arm_current(const ah_vehicle_t *p, const ah_arm_gains_t *g, const double tau[AH_NUM_JOINTS],
                   const double *vel_ref, double current[AH_NUM_JOINTS], int *flags)
{
    double out[AH_NUM_JOINTS];
    int j;
    if (!p || !g || !tau || !current) return AH_ERR_ARG;
    if (!ah_all_finite(tau, AH_NUM_JOINTS) || (vel_ref && !ah_all_finite(vel_ref, AH_NUM_JOINTS)))
        return AH_ERR_NONFINITE;
    for (j = 0; j < AH_NUM_JOINTS; ++j) {
        double t = tau[j];
        /* friction compensation from the REFERENCE velocity (not the measured one,
         * which would feed the sign noise of a resting joint back as torque) */
        if (g->friction_comp && vel_ref) t -= ah_joint_friction(p, vel_ref[j], g->friction_v_eps);
        out[j] = ah_servo_current(p, t, g->deadband); /* eq 4.5 inverse */
        if (fabs(out[j]) > g->current_max[j]) {
            out[j] = clampd(out[j], -g->current_max[j], g->current_max[j]);
            if (flags) *flags |= AH_ARM_CURRENT_CLAMPED;
        }
    }
    for (j = 0; j < AH_NUM_JOINTS; ++j) current[j] = out[j];
    return AH_OK;
}
