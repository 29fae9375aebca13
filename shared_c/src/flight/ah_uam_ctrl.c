/* ah_uam_ctrl.c — manipulator-aware control step (see ah_uam_ctrl.h). */
#include "aerohook/ah_uam_ctrl.h"
#include "aerohook/ah_control_defaults.h"

#include <math.h>

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

int ah_uam_init(ah_uam_ctrl_t *c, const ah_vehicle_t *p)
{
    int st;
    if (!c || !p) return AH_ERR_ARG;
    if (ah_vehicle_check(p) != AH_OK) return AH_ERR_RANGE;
    c->vehicle = *p;
    if ((st = ah_dyn_model_from_vehicle(p, &c->model)) != AH_OK) return st;
    if ((st = ah_alloc_init(&c->alloc, p)) != AH_OK) return st;
    if ((st = ah_ctrl_default_gains(p, &c->base)) != AH_OK) return st;
    if ((st = ah_arm_default_gains(p, &c->arm)) != AH_OK) return st;
    c->ff = AH_UAM_FF_DEFAULT; /* UAM_FF of params.toml: AH_UAM_FF_BASE | AH_UAM_FF_JOINT */
    return AH_OK;
}

void ah_uam_reset(ah_uam_state_t *s)
{
    ah_ctrl_reset(&s->base);
    ah_arm_reset(&s->arm);
    s->f_arm_W[0] = s->f_arm_W[1] = s->f_arm_W[2] = 0.0;
    s->alloc_flags = 0;
    s->arm_flags = 0;
    s->thrust_limited = 0;
    s->theta_dot_prev[0] = s->theta_dot_prev[1] = 0.0;
    s->theta_ddot_est[0] = s->theta_ddot_est[1] = 0.0;
    s->have_theta_dot = 0;
}

int ah_uam_step(const ah_uam_ctrl_t *c, ah_uam_state_t *s, const ah_uam_setpoint_t *sp, const double xi[AH_NQ],
                const double nu[AH_NV], double dt, double battery_v, ah_uam_output_t *out)
{
    ah_uam_state_t ns;   /* work on a copy: a failure half-way leaves *s untouched */
    ah_uam_output_t o;
    ah_ctrl_pos_setpoint_t psp;
    ah_alloc_result_t ar;
    double q[4], thrust_rigid, thrust_raw, thrust_unclamped, acc_W[3], u[AH_NV];
    int i, st, sat_rp, sat_pos, ff_base, ff_joint;
    if (!c || !s || !sp || !xi || !nu || !out || !(dt > 0.0) || !isfinite(dt)) return AH_ERR_ARG;
    if (!ah_all_finite(xi, AH_NQ) || !ah_all_finite(nu, AH_NV) || !ah_all_finite(sp->p, 3) ||
        !ah_all_finite(sp->v, 3) || !ah_all_finite(sp->a, 3) || !isfinite(sp->yaw) ||
        !ah_all_finite(sp->joint_target, AH_NUM_JOINTS) || !isfinite(battery_v))
        return AH_ERR_NONFINITE;
    for (i = 0; i < 4; ++i) q[i] = xi[3 + i];
    if (ah_quat_normalize(q) != AH_OK) return AH_ERR_SINGULAR;
    ns = *s;
    ff_base = (c->ff & AH_UAM_FF_BASE) != 0;
    ff_joint = (c->ff & AH_UAM_FF_JOINT) != 0;
    /* anti-windup from the last allocation: roll/pitch cut freezes the rate loop,
     * any thrust shift too the position loop; a clamped current the joint loop */
    sat_rp = (s->alloc_flags & AH_ALLOC_RP_REDUCED) != 0;
    sat_pos = (s->alloc_flags & (AH_ALLOC_RP_REDUCED | AH_ALLOC_THRUST_SHIFTED)) != 0 || s->thrust_limited;

    /* 1. arm reference */
    ns.arm_flags = 0;
    st = ah_arm_traj_step(&c->arm, &ns.arm.traj, sp->joint_target, xi + 7, dt, &ns.arm_flags);
    if (st != AH_OK) return st;

    /* 2. position loop */
    for (i = 0; i < 3; ++i) { psp.p[i] = sp->p[i]; psp.v[i] = sp->v[i]; psp.a[i] = sp->a[i]; }
    psp.yaw = sp->yaw;
    st = ah_ctrl_position_ex(&c->base, &ns.base, &psp, xi, nu, q, dt, sat_pos, ff_base ? s->f_arm_W : NULL,
                             &thrust_rigid, o.q_des, acc_W);
    if (st != AH_OK) return st;

    /* 3. rate and joint loops -> desired accelerations */
    st = ah_ctrl_rate_accel(&c->base, &ns.base, q, o.q_des, nu + 3, NULL, dt, sat_rp, o.nu_dot_cmd + 3);
    if (st != AH_OK) return st;
    st = ah_arm_accel_cmd(&c->arm, &ns.arm, xi + 7, nu + 6, dt, (s->arm_flags & AH_ARM_CURRENT_CLAMPED) != 0,
                          o.nu_dot_cmd + 6);
    if (st != AH_OK) return st;
    for (i = 0; i < 3; ++i) o.nu_dot_cmd[i] = acc_W[i];
    {
        /* the rigid thrust before ah_ctrl_position's clamp: m (a_cmd - g_W) . z_B */
        double f_W[3] = {acc_W[0], acc_W[1], acc_W[2] + c->base.gravity}, f_B[3];
        ah_quat_rotate_inv(q, f_W, f_B);
        thrust_unclamped = c->base.mass * f_B[2];
    }

    /* the joints' actual acceleration: a first-order filtered difference of the
     * measured rates (AH_UAM_JOINT_ACC_TAU_MS) */
    for (i = 0; i < AH_NUM_JOINTS; ++i) {
        if (ns.have_theta_dot) {
            double raw = (nu[6 + i] - ns.theta_dot_prev[i]) / dt;
            ns.theta_ddot_est[i] += dt / (AH_UAM_JOINT_ACC_TAU_MS * 1e-3 + dt) * (raw - ns.theta_ddot_est[i]);
        }
        ns.theta_dot_prev[i] = nu[6 + i];
    }
    ns.have_theta_dot = 1;

    /* 4. inverse dynamics with the desired accelerations: the joint torques for the
     * commanded joint accelerations, the base wrench for the commanded base
     * accelerations with the joints moving as they really do */
    if (ff_base || ff_joint) {
        st = ah_rnea_md(&c->model, xi, nu, o.nu_dot_cmd, u);
        if (st != AH_OK) return st;
    } else {
        for (i = 0; i < AH_NV; ++i) u[i] = 0.0;
    }
    if (ff_base) {
        double nd[AH_NV], ub[AH_NV];
        for (i = 0; i < AH_NV; ++i) nd[i] = o.nu_dot_cmd[i];
        for (i = 0; i < AH_NUM_JOINTS; ++i) nd[6 + i] = ns.theta_ddot_est[i];
        st = ah_rnea_md(&c->model, xi, nu, nd, ub);
        if (st != AH_OK) return st;
        for (i = 0; i < 6; ++i) u[i] = ub[i];
    }
    if (ff_base) {
        /* the force the rotors must make, in {W}, minus the rigid part m (a - g_W):
         * the arm's share, used by the next position step */
        double f_W[3];
        ah_quat_rotate(q, u, f_W);
        for (i = 0; i < 3; ++i) ns.f_arm_W[i] = f_W[i] - c->base.mass * acc_W[i];
        ns.f_arm_W[2] -= c->base.mass * c->base.gravity;
        o.wrench[0] = clampd(u[2], c->base.thrust_min, c->base.thrust_max); /* f_B . z_B */
        thrust_raw = u[2];
        for (i = 0; i < 3; ++i) o.wrench[1 + i] = u[3 + i];
    } else {
        double jw[3], gyro[3], ja[3];
        ns.f_arm_W[0] = ns.f_arm_W[1] = ns.f_arm_W[2] = 0.0;
        o.wrench[0] = thrust_rigid;
        thrust_raw = thrust_unclamped;
        ah_m3_mulv(c->base.inertia, o.nu_dot_cmd + 3, ja);
        ah_m3_mulv(c->base.inertia, nu + 3, jw);
        ah_v3_cross(nu + 3, jw, gyro);
        for (i = 0; i < 3; ++i) o.wrench[1 + i] = ja[i] + gyro[i];
    }
    for (i = 0; i < AH_NUM_JOINTS; ++i)
        o.joint_torque[i] = ff_joint ? u[6 + i] : c->arm.inertia_nom[i] * o.nu_dot_cmd[6 + i];
    for (i = 0; i < AH_NV; ++i) o.u_ff[i] = (ff_base || ff_joint) ? u[i] : 0.0;

    /* 5. allocation and currents */
    st = ah_alloc_solve(&c->alloc, o.wrench, battery_v, &ar);
    if (st != AH_OK) return st;
    st = ah_arm_current(&c->vehicle, &c->arm, o.joint_torque, ns.arm.traj.vel, o.joint_current, &ns.arm_flags);
    if (st != AH_OK) return st;
    for (i = 0; i < AH_NUM_ROTORS; ++i) o.throttle[i] = ar.u[i];
    for (i = 0; i < 4; ++i) o.achieved[i] = ar.achieved[i];
    for (i = 0; i < AH_NUM_JOINTS; ++i) {
        o.joint_ref[i] = ns.arm.traj.pos[i];
        o.joint_ref_vel[i] = ns.arm.traj.vel[i];
    }
    o.alloc_flags = ns.alloc_flags = ar.flags;
    o.arm_flags = ns.arm_flags;
    /* small tolerance: a thrust exactly at the clamp from an unclamped request is not a limit */
    o.thrust_limited = ns.thrust_limited =
        thrust_raw > c->base.thrust_max * (1.0 + 1e-9) || thrust_raw < c->base.thrust_min * (1.0 - 1e-9);
    *s = ns;
    *out = o;
    return AH_OK;
}
