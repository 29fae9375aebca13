/* ah_rnea.c — recursive Newton-Euler inverse dynamics for the floating base and
 * the two revolute joints (Featherstone, Rigid Body Dynamics Algorithms, 2008,
 * ch. 5, with a moving base):
 * given nu_dot, the base wrench [f_t; tau_t] and the joint torques that produce it.
 * Gravity by the uniform-field trick of ah_aba.c: a'_i = a_i - a_g,i. */
#include "ah_spatial.h"

#include "aerohook/ah_math.h"

int ah_rnea_md(const ah_dyn_model_t *m, const double xi[9], const double nu[8], const double nu_dot[8], double u_B[8])
{
    ah_dyn_pose_t ps;
    double v[AH_NUM_BODIES][6], a[AH_NUM_BODIES][6], f[AH_NUM_BODIES][6];
    double gW[3], gB[3], aB[3], wxv[3], Iv[6], out[8];
    int i, k, st;

    if (!m || !xi || !nu || !nu_dot || !u_B) return AH_ERR_ARG;
    if (!ah_all_finite(nu, 8) || !ah_all_finite(nu_dot, 8)) return AH_ERR_NONFINITE;
    st = ah_dyn_pose(m, xi, &ps);
    if (st != AH_OK) return st;

    /* entry: v_B = R^T v_W; spatial base acceleration v_B_dot = R^T a_W - omega x v_B,
     * minus gravity (a'_0 = a_0 - [R^T g_W; 0]) */
    ah_m3_tmulv(ps.R, nu, v[0]);
    for (i = 0; i < 3; ++i) v[0][3 + i] = nu[3 + i];
    ah_v3_set(gW, 0.0, 0.0, -m->gravity);
    ah_m3_tmulv(ps.R, gW, gB);
    ah_m3_tmulv(ps.R, nu_dot, aB);
    ah_v3_cross(v[0] + 3, v[0], wxv);
    for (i = 0; i < 3; ++i) {
        a[0][i] = aB[i] - wxv[i] - gB[i];
        a[0][3 + i] = nu_dot[3 + i];
    }

    /* outward: velocities and accelerations */
    for (k = 1; k < AH_NUM_BODIES; ++k) {
        const double *R = ps.Rj + 9 * (k - 1), *p = ps.pj + 3 * (k - 1);
        double qd = nu[5 + k];
        ah_dyn_motion_to_child(R, p, v[k - 1], v[k]);
        v[k][5] += qd;
        ah_dyn_motion_to_child(R, p, a[k - 1], a[k]);
        /* + v x (S qd) + S qdd */
        a[k][0] += v[k][1] * qd;
        a[k][1] -= v[k][0] * qd;
        a[k][3] += v[k][4] * qd;
        a[k][4] -= v[k][3] * qd;
        a[k][5] += nu_dot[5 + k];
    }
    /* body forces f = I a' + v x* I v */
    for (k = 0; k < AH_NUM_BODIES; ++k) {
        ah_dyn_body_apply(m, k, a[k], f[k]);
        ah_dyn_body_apply(m, k, v[k], Iv);
        {
            double vxIv[6];
            ah_dyn_cross_force(v[k], Iv, vxIv);
            for (i = 0; i < 6; ++i) f[k][i] += vxIv[i];
        }
    }
    /* inward: joint torques and the wrench the base must receive */
    for (k = AH_NUM_BODIES - 1; k >= 1; --k) {
        out[5 + k] = f[k][5];
        ah_dyn_force_to_parent_add(ps.Rj + 9 * (k - 1), ps.pj + 3 * (k - 1), f[k], f[k - 1]);
    }
    for (i = 0; i < 6; ++i) out[i] = f[0][i];
    return ah_dyn_store8(out, u_B);
}

int ah_rnea(const ah_vehicle_t *p, const double xi[9], const double nu[8], const double nu_dot[8], double u_B[8])
{
    return ah_dyn3_from_vehicle(ah_rnea_md, p, xi, nu, nu_dot, u_B);
}
