/* ah_dyn_kernels.h — internal: the straight-line ABA, RNEA, CRBA and frames kernels
 * on the poses of ah_dyn_lane.h. Each takes the per-state rotations (R of the base,
 * Rj of the joints) and the state, writes its result and, where the algorithm can
 * fail numerically, returns the smallest pivot (> 0 when the solve was sound). No
 * input checks here: the single entries (ah_aba.c, ...) check first, the batch loops
 * (ah_dyn_batch.c) flag a row afterwards and let the single entry redo it.
 * Gravity by the uniform-field trick of ah_aba.c: a'_i = a_i - a_g,i. */
#ifndef AH_DYN_KERNELS_H
#define AH_DYN_KERNELS_H

#include "ah_dyn_lane.h"

/* the ABA and its helpers (ah_lane_dot6, _cj, _rigid_e6, _dot_cj, _rigid_apply_cj,
 * _rigid_solve, _composite, _aba) for double, from ah_dyn_aba_t.h with the element-type
 * macros of ah_dyn_lane.h */
#include "ah_dyn_aba_t.h"

/* RNEA's outward step over a joint: v = X vp + S qd, a = X ap + v x S qd + S qdd */
AH_LANE_FN void ah_lane_rnea_joint(const double R[9], const double p[3], const double vp[6], const double ap[6],
                                   double qd, double qdd, double v[6], double a[6])
{
    double c[6];
    int i;
    ah_lane_motion_in(R, p, vp, v);
    v[5] += qd;
    ah_lane_motion_in(R, p, ap, a);
    ah_lane_cj(v, qd, c);
    AH_UNROLL
    for (i = 0; i < 6; ++i) a[i] += c[i];
    a[5] += qdd;
}

/* the net force on body k: f = I a + v x* I v */
AH_LANE_FN void ah_lane_rnea_force(const ah_dyn_model_t *m, int k, const double v[6], const double a[6], double f[6])
{
    double Iv[6], t[6];
    int i;
    ah_lane_rigid_apply(m->mass[k], m->mcom + 3 * k, m->inertia_o + 9 * k, a, f);
    ah_lane_rigid_apply(m->mass[k], m->mcom + 3 * k, m->inertia_o + 9 * k, v, Iv);
    ah_lane_cross_force(v, Iv, t);
    AH_UNROLL
    for (i = 0; i < 6; ++i) f[i] += t[i];
}

/* The RNEA's entry: v_B = R^T v_W; v_B_dot = R^T a_W - omega x v_B, minus gravity [R^T g_W; 0] */
AH_LANE_FN void ah_lane_rnea_entry(const ah_dyn_model_t *m, const double R[9], const double nu[8], const double nd[8],
                                   double v0[6], double a0[6])
{
    double t3[3], wxv[3];
    ah_lane_tmulv(R, nu, v0);
    v0[3] = nu[3];
    v0[4] = nu[4];
    v0[5] = nu[5];
    ah_lane_tmulv(R, nd, t3);
    ah_lane_cross(v0 + 3, v0, wxv);
    a0[0] = t3[0] - wxv[0] + m->gravity * R[6];
    a0[1] = t3[1] - wxv[1] + m->gravity * R[7];
    a0[2] = t3[2] - wxv[2] + m->gravity * R[8];
    a0[3] = nd[3];
    a0[4] = nd[4];
    a0[5] = nd[5];
}

/* Inverse dynamics, recursive Newton-Euler (RBDA ch. 5, Table 5.1, with a moving base):
 * the u_B = [f_t; tau_t; tau_J] that produces nu_dot. */
AH_LANE_FN void ah_lane_rnea(const ah_dyn_model_t *m, const double R[9], const double Rj[18], const double nu[8],
                                const double nd[8], double out[8])
{
    const double *R1 = Rj, *R2 = Rj + 9, *p1 = m->joint_p, *p2 = m->joint_p + 3;
    double v0[6], v1[6], v2[6], a0[6], a1[6], a2[6], f0[6], f1[6], f2[6], t6[6];
    int i;
    ah_lane_rnea_entry(m, R, nu, nd, v0, a0);
    /* outward: v = X v + S qd, a = X a + v x S qd + S qdd; body forces f = I a + v x* I v */
    ah_lane_rnea_joint(R1, p1, v0, a0, nu[6], nd[6], v1, a1);
    ah_lane_rnea_joint(R2, p2, v1, a1, nu[7], nd[7], v2, a2);
    ah_lane_rnea_force(m, 2, v2, a2, f2);
    ah_lane_rnea_force(m, 1, v1, a1, f1);
    ah_lane_rnea_force(m, 0, v0, a0, f0);
    /* inward: joint torques tau = S^T f, the parent receives X^T f */
    out[7] = f2[5];
    ah_lane_force_out(R2, p2, f2, t6);
    AH_UNROLL
    for (i = 0; i < 6; ++i) f1[i] += t6[i];
    out[6] = f1[5];
    ah_lane_force_out(R1, p1, f1, t6);
    AH_UNROLL
    for (i = 0; i < 6; ++i) out[i] = f0[i] + t6[i];
}

/* Mass matrix in nu coordinates by the composite-rigid-body algorithm (RBDA ch. 6,
 * Table 6.2; floating base ch. 9): see ah_crba.c for the nu mapping M = T^T M_s T. */
AH_LANE_FN void ah_lane_crba(const ah_dyn_model_t *m, const double R[9], const double Rj[18], double out[64])
{
    const double *R1 = Rj, *R2 = Rj + 9, *p1 = m->joint_p, *p2 = m->joint_p + 3;
    double cm1, ch1[3], cI1[9], cm0, ch0[3], cI0[9], F1[6], F2[6], F2b[6], F1b[6], F2c[6];
    int i, j;
    /* composite inertias, rigid: C_2 = I_2, C_1 = I_1 + X^T C_2 X, C_0 = I_0 + X^T C_1 X */
    ah_lane_composite(m, 1, R2, p2, m->mass[2], m->mcom + 6, m->inertia_o + 18, &cm1, ch1, cI1);
    ah_lane_composite(m, 0, R1, p1, cm1, ch1, cI1, &cm0, ch0, cI0);
    /* joint columns F = C_k S, carried inward: H_ij = S_i^T X^T ... F_j */
    ah_lane_rigid_e6(m->mcom + 6, m->inertia_o + 18, F2);
    ah_lane_rigid_e6(ch1, cI1, F1);
    ah_lane_force_out(R2, p2, F2, F2b);   /* joint 2's column in {L1} */
    ah_lane_force_out(R1, p1, F2b, F2c);  /* ... and in {B} */
    ah_lane_force_out(R1, p1, F1, F1b);   /* joint 1's column in {B} */
    /* base block in nu coordinates: [[m 1, -R [h]x], [[h]x R^T, I_o]] (ah_crba.c) */
    AH_UNROLL
    for (i = 0; i < 3; ++i) {
        const double *r = R + 3 * i;
        out[8 * i + 0] = i == 0 ? cm0 : 0.0;
        out[8 * i + 1] = i == 1 ? cm0 : 0.0;
        out[8 * i + 2] = i == 2 ? cm0 : 0.0;
        /* -(R [h]x)_ij, [h]x = [[0,-h2,h1],[h2,0,-h0],[-h1,h0,0]] */
        out[8 * i + 3] = -(r[1] * ch0[2] - r[2] * ch0[1]);
        out[8 * i + 4] = -(r[2] * ch0[0] - r[0] * ch0[2]);
        out[8 * i + 5] = -(r[0] * ch0[1] - r[1] * ch0[0]);
        out[8 * i + 6] = r[0] * F1b[0] + r[1] * F1b[1] + r[2] * F1b[2];
        out[8 * i + 7] = r[0] * F2c[0] + r[1] * F2c[1] + r[2] * F2c[2];
        AH_UNROLL
        for (j = 0; j < 3; ++j) out[8 * (3 + i) + 3 + j] = cI0[3 * i + j];
        out[8 * (3 + i) + 6] = F1b[3 + i];
        out[8 * (3 + i) + 7] = F2c[3 + i];
    }
    out[8 * 6 + 6] = F1[5];
    out[8 * 6 + 7] = F2b[5];
    out[8 * 7 + 7] = F2[5];
    /* exactly symmetric: mirror the upper triangle */
    AH_UNROLL
    for (i = 0; i < 8; ++i)
        AH_UNROLL
        for (j = i + 1; j < 8; ++j) out[8 * j + i] = out[8 * i + j];
}

/* Forward kinematics: ^W T_B (eq 3.18), ^W T_L1, ^W T_L2 (eq 3.32 chained) and the hook,
 * four row-major 4x4 transforms. Row i of a product A [R p; 0 1] depends on row i of A
 * only, so the chain runs one row at a time through the three transforms: in a batch
 * loop, 4 + 4 values stay live per row instead of two whole frames. */
AH_LANE_FN void ah_lane_row_next(const double a[4], const double R[9], const double p[3], double c[4])
{
    c[0] = a[0] * R[0] + a[1] * R[3] + a[2] * R[6];
    c[1] = a[0] * R[1] + a[1] * R[4] + a[2] * R[7];
    c[2] = a[0] * R[2] + a[1] * R[5] + a[2] * R[8];
    c[3] = a[0] * p[0] + a[1] * p[1] + a[2] * p[2] + a[3];
}

AH_LANE_FN void ah_lane_frames(const ah_dyn_model_t *m, const double R[9], const double Rj[18], const double xi[9],
                                  double T[64])
{
    int i, f;
    AH_UNROLL
    for (i = 0; i < 3; ++i) {
        T[4 * i + 0] = R[3 * i + 0];
        T[4 * i + 1] = R[3 * i + 1];
        T[4 * i + 2] = R[3 * i + 2];
        T[4 * i + 3] = xi[i];
        ah_lane_row_next(T + 4 * i, Rj, m->joint_p, T + 16 + 4 * i);
        ah_lane_row_next(T + 16 + 4 * i, Rj + 9, m->joint_p + 3, T + 32 + 4 * i);
        ah_lane_row_next(T + 32 + 4 * i, m->hook_R, m->hook_p, T + 48 + 4 * i);
    }
    AH_UNROLL
    for (f = 0; f < 64; f += 16) {
        T[f + 12] = 0.0;
        T[f + 13] = 0.0;
        T[f + 14] = 0.0;
        T[f + 15] = 1.0;
    }
}

#endif /* AH_DYN_KERNELS_H */
