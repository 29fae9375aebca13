/* ah_uam_ctrl.c — manipulator-aware control step (see ah_uam_ctrl.h). */
#include "aerohook/ah_uam_ctrl.h"
#include "aerohook/ah_control_defaults.h"

#include <math.h>

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

#include "ah_dyn_kernels.h"
#include "ah_spatial.h"

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* The inward half of the RNEA (ah_lane_rnea) from joint accelerations on: the bodies'
 * accelerations a1 (before its own joint's qdd) and the shared terms t = v x* I v. */
static void rnea_tail(const ah_dyn_model_t *m, const double Rj[18], const double a1pre[6],
                      const double c2[6], const double t1[6], const double t2[6], const double f0[6], double qdd1,
                      double qdd2, double out[8])
{
    const double *R1 = Rj, *R2 = Rj + 9, *p1 = m->joint_p, *p2 = m->joint_p + 3;
    double a1[6], a2[6], f1[6], f2[6], t6[6];
    int i;
    for (i = 0; i < 6; ++i) a1[i] = a1pre[i];
    a1[5] += qdd1;
    ah_lane_motion_in(R2, p2, a1, a2);
    for (i = 0; i < 6; ++i) a2[i] += c2[i];
    a2[5] += qdd2;
    ah_lane_rigid_apply(m->mass[2], m->mcom + 6, m->inertia_o + 18, a2, f2);
    for (i = 0; i < 6; ++i) f2[i] += t2[i];
    ah_lane_rigid_apply(m->mass[1], m->mcom + 3, m->inertia_o + 9, a1, f1);
    for (i = 0; i < 6; ++i) f1[i] += t1[i];
    out[7] = f2[5];
    ah_lane_force_out(R2, p2, f2, t6);
    for (i = 0; i < 6; ++i) f1[i] += t6[i];
    out[6] = f1[5];
    ah_lane_force_out(R1, p1, f1, t6);
    for (i = 0; i < 6; ++i) out[i] = f0[i] + t6[i];
}

/* ah_rnea_md for nd and, unless qdd_b is NULL, again for nd with the joint
 * accelerations qdd_b: the pose, the velocities, the base acceleration and each body's
 * v x* I v are the same for both, computed once. Each result comes from the same
 * operations as ah_rnea_md's, so bit-identical results and the same status (the first
 * failure of the two). With qdd_b NULL it stands in for ah_rnea_md, so the image
 * carries one RNEA, not two. */
static int rnea_pair(const ah_dyn_model_t *m, const double xi[9], const double nu[8], const double nd[8],
                     const double qdd_b[2], double u_a[8], double u_b[8])
{
    const double *R1, *R2, *p1 = m->joint_p, *p2 = m->joint_p + 3;
    double R[9], Rj[18], v0[6], v1[6], v2[6], a0[6], a1[6], c[6], c2[6], Iv[6], t0[6], t1[6], t2[6], f0[6];
    double out_a[8], out_b[8];
    int i, st;
    if (!ah_all_finite(nu, 8) || !ah_all_finite(nd, 8)) return AH_ERR_NONFINITE;
    if ((st = ah_dyn_pose(m, xi, R, Rj)) != AH_OK) return st;
    R1 = Rj;
    R2 = Rj + 9;
    /* ah_lane_rnea's entry and outward pass up to the joints' own accelerations */
    ah_lane_rnea_entry(m, R, nu, nd, v0, a0);
    ah_lane_motion_in(R1, p1, v0, v1); /* ah_lane_rnea_joint, joint 1 */
    v1[5] += nu[6];
    ah_lane_motion_in(R1, p1, a0, a1);
    ah_lane_cj(v1, nu[6], c);
    for (i = 0; i < 6; ++i) a1[i] += c[i];
    ah_lane_motion_in(R2, p2, v1, v2); /* joint 2: its velocity and v x S qd */
    v2[5] += nu[7];
    ah_lane_cj(v2, nu[7], c2);
    /* ah_lane_rnea_force's v x* I v per body, and the base's whole force */
    ah_lane_rigid_apply(m->mass[2], m->mcom + 6, m->inertia_o + 18, v2, Iv);
    ah_lane_cross_force(v2, Iv, t2);
    ah_lane_rigid_apply(m->mass[1], m->mcom + 3, m->inertia_o + 9, v1, Iv);
    ah_lane_cross_force(v1, Iv, t1);
    ah_lane_rigid_apply(m->mass[0], m->mcom, m->inertia_o, a0, f0);
    ah_lane_rigid_apply(m->mass[0], m->mcom, m->inertia_o, v0, Iv);
    ah_lane_cross_force(v0, Iv, t0);
    for (i = 0; i < 6; ++i) f0[i] += t0[i];
    rnea_tail(m, Rj, a1, c2, t1, t2, f0, nd[6], nd[7], out_a);
    if ((st = ah_dyn_store8(out_a, u_a)) != AH_OK || !qdd_b) return st;
    if (!isfinite(qdd_b[0]) || !isfinite(qdd_b[1])) return AH_ERR_NONFINITE;
    rnea_tail(m, Rj, a1, c2, t1, t2, f0, qdd_b[0], qdd_b[1], out_b);
    return ah_dyn_store8(out_b, u_b);
}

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
    if (ff_base) { /* both: the second differs only in the joints' accelerations */
        double ub[AH_NV];
        st = rnea_pair(&c->model, xi, nu, o.nu_dot_cmd, ns.theta_ddot_est, u, ub);
        if (st != AH_OK) return st;
        for (i = 0; i < 6; ++i) u[i] = ub[i];
    } else if (ff_joint) {
        st = rnea_pair(&c->model, xi, nu, o.nu_dot_cmd, NULL, u, NULL);
        if (st != AH_OK) return st;
    } else {
        for (i = 0; i < AH_NV; ++i) u[i] = 0.0;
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
