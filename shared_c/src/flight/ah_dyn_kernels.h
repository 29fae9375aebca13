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

AH_LANE_FN double ah_lane_dot6(const double a[6], const double b[6])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5];
}

/* the velocity-product term c = v x (S qd) of a revolute-z joint, S = e_6 (RBDA Table 7.1) */
AH_LANE_FN void ah_lane_cj(const double v[6], double qd, double c[6])
{
    c[0] = v[1] * qd;
    c[1] = -v[0] * qd;
    c[2] = 0.0;
    c[3] = v[4] * qd;
    c[4] = -v[3] * qd;
    c[5] = 0.0;
}

/* I e_6 for a rigid inertia: the force of a unit rotation about z, [-h x z; Io z] */
AH_LANE_FN void ah_lane_rigid_e6(const double h[3], const double Io[9], double o[6])
{
    o[0] = -h[1];
    o[1] = h[0];
    o[2] = 0.0;
    o[3] = Io[2];
    o[4] = Io[5];
    o[5] = Io[8];
}

/* a . c for a velocity-product term c of ah_lane_cj (c[2] = c[5] = 0): the terms of
 * ah_lane_dot6 that are not exact zeros, in its order (so the same sum) */
AH_LANE_FN double ah_lane_dot_cj(const double a[6], const double c[6])
{
    return a[0] * c[0] + a[1] * c[1] + a[3] * c[3] + a[4] * c[4];
}

/* f = I c (ah_lane_rigid_apply) for a velocity-product term c of ah_lane_cj
 * (c[2] = c[5] = 0), without the products with those zeros */
AH_LANE_FN void ah_lane_rigid_apply_cj(double ms, const double h[3], const double Io[9], const double c[6],
                                       double f[6])
{
    f[0] = ms * c[0] + h[2] * c[4];
    f[1] = ms * c[1] - h[2] * c[3];
    f[2] = -(h[0] * c[4] - h[1] * c[3]);
    f[3] = Io[0] * c[3] + Io[1] * c[4] - h[2] * c[1];
    f[4] = Io[3] * c[3] + Io[4] * c[4] + h[2] * c[0];
    f[5] = Io[6] * c[3] + Io[7] * c[4] + (h[0] * c[1] - h[1] * c[0]);
}

/* x = C^-1 b for a rigid inertia C = (m, h, Io) without a 6x6 matrix:
 * m x - h x y = b_f and h x x + Io y = b_n give y = Ic^-1 (b_n - h x b_f / m),
 * x = (b_f + h x y) / m, where Ic = Io + (h h^T - |h|^2 1) / m is the rotational inertia
 * about the centre of mass; Ic^-1 = adj(Ic) / det(Ic) is passed in (ic, im = 1/m). */
AH_LANE_FN void ah_lane_rigid_solve(const double h[3], double im, const double ic[9], const double b[6],
                                       double x[6])
{
    double t[3], r[3];
    ah_lane_cross(h, b, t);
    r[0] = b[3] - t[0] * im;
    r[1] = b[4] - t[1] * im;
    r[2] = b[5] - t[2] * im;
    ah_lane_mulv(ic, r, x + 3);
    ah_lane_cross(h, x + 3, t);
    x[0] = (b[0] + t[0]) * im;
    x[1] = (b[1] + t[1]) * im;
    x[2] = (b[2] + t[2]) * im;
}

/* (cm, ch, cI) = body k's rigid inertia plus a child's (cmc, chc, cIc) carried over
 * the joint (R, p): a composite rigid inertia, RBDA ch. 6 */
AH_LANE_FN void ah_lane_composite(const ah_dyn_model_t *m, int k, const double R[9], const double p[3], double cmc,
                                  const double chc[3], const double cIc[9], double *cm, double ch[3], double cI[9])
{
    int i;
    *cm = m->mass[k];
    AH_UNROLL
    for (i = 0; i < 3; ++i) ch[i] = m->mcom[3 * k + i];
    AH_UNROLL
    for (i = 0; i < 9; ++i) cI[i] = m->inertia_o[9 * k + i];
    ah_lane_rigid_out(R, p, cmc, chc, cIc, cm, ch, cI);
}

/* Forward dynamics, Featherstone's articulated-body algorithm (RBDA ch. 7, Table 7.1)
 * with the floating base of ch. 9, on this topology:
 * - pass 2 keeps each articulated inertia as a rigid inertia plus rank-1 terms:
 *   I^a_2 = I_2 - U_2 U_2^T / D_2, and I^A_1 = I_1 + X^T I_2 X - W W^T / D_2 with
 *   W = X^T U_2, so the congruences are rigid-body transforms (10 numbers, not 36) and
 *   a force transform per rank-1 term; I^A_0 = C_0 - Y D^-1 Y^T with C_0 the composite
 *   rigid inertia of all three bodies and Y the two joint columns carried to {B};
 * - the base solve I^A_0 a_0 = -p^A_0 by the matrix inversion lemma:
 *   (C - Y G Y^T)^-1 = C^-1 + C^-1 Y (G^-1 - Y^T C^-1 Y)^-1 Y^T C^-1, G = diag(1/D_2, 1/D_1),
 *   with C^-1 of the rigid C_0 in closed form (ah_lane_rigid_solve) and a 2x2 system.
 * - pass 3 needs only the joint accelerations: U.(X a + c) = (X^T U).a + U.c, so with
 *   W_2 = X_2^T U_2, V = X_1^T U_1 and W = X_1^T W_2 (pass 2 has them) each is a few dot
 *   products, and W.a_0, V.a_0 come from the base solve's own products.
 * Returns the smallest pivot: D_1, D_2, the leading minors of I_c and of the 2x2 system. */
AH_LANE_FN double ah_lane_aba(const ah_dyn_model_t *m, const double R[9], const double Rj[18], const double nu[8],
                                 const double u[8], double out[8])
{
    const double *R1 = Rj, *R2 = Rj + 9, *p1 = m->joint_p, *p2 = m->joint_p + 3;
    const double *h2 = m->mcom + 6, *Io2 = m->inertia_o + 18;
    double v0[6], v1[6], v2[6], c1[6], c2[6], f[6], pA0[6], pA1[6], pA2[6], t6[6];
    double U2[6], U1[6], W2[6], W[6], V[6], pa[6], a0[6], x[6], cw[6], cv[6];
    double cm1, ch1[3], cI1[9], cm0, ch0[3], cI0[9];
    double D2, D1, iD2, iD1, uu2, uu1, g, gw, im, ic[9], Ic[9], det, s11, s12, s22, ds, piv, qdd1, qdd2;
    double u2c2, w2c1, u1c1, wcw, wcv, vcv, wa0, va0;
    double gB[3], lin[3], wxv[3];
    int i;

    /* pass 1 (outward): velocities, velocity products, bias forces p = v x* I v */
    ah_lane_tmulv(R, nu, v0); /* v_B = R^T v_W */
    v0[3] = nu[3];
    v0[4] = nu[4];
    v0[5] = nu[5];
    ah_lane_motion_in(R1, p1, v0, v1);
    v1[5] += nu[6];
    ah_lane_cj(v1, nu[6], c1);
    ah_lane_motion_in(R2, p2, v1, v2);
    v2[5] += nu[7];
    ah_lane_cj(v2, nu[7], c2);
    ah_lane_rigid_apply(m->mass[0], m->mcom, m->inertia_o, v0, f);
    ah_lane_cross_force(v0, f, pA0);
    AH_UNROLL
    for (i = 0; i < 6; ++i) pA0[i] -= u[i]; /* the rotor wrench acts on the base at the {B} origin */
    ah_lane_rigid_apply(m->mass[1], m->mcom + 3, m->inertia_o + 9, v1, f);
    ah_lane_cross_force(v1, f, pA1);
    ah_lane_rigid_apply(m->mass[2], h2, Io2, v2, f);
    ah_lane_cross_force(v2, f, pA2);

    /* pass 2 (inward), body 2: U = I^A S, D = S^T U, u = tau - S^T p^A,
     * p^a = p^A + I^a c + U u / D = p^A + I c + U (u - U.c) / D */
    ah_lane_rigid_e6(h2, Io2, U2);
    D2 = U2[5];
    iD2 = 1.0 / D2;
    uu2 = u[7] - pA2[5];
    ah_lane_rigid_apply_cj(m->mass[2], h2, Io2, c2, t6);
    u2c2 = ah_lane_dot_cj(U2, c2);
    g = (uu2 - u2c2) * iD2;
    AH_UNROLL
    for (i = 0; i < 6; ++i) pa[i] = pA2[i] + t6[i] + U2[i] * g;
    ah_lane_force_out(R2, p2, pa, t6);
    AH_UNROLL
    for (i = 0; i < 6; ++i) pA1[i] += t6[i];
    ah_lane_force_out(R2, p2, U2, W2);
    ah_lane_composite(m, 1, R2, p2, m->mass[2], h2, Io2, &cm1, ch1, cI1);

    /* body 1: I^A_1 = C_1 - W2 W2^T / D2 */
    ah_lane_rigid_e6(ch1, cI1, U1);
    gw = W2[5] * iD2;
    AH_UNROLL
    for (i = 0; i < 6; ++i) U1[i] -= W2[i] * gw;
    D1 = U1[5];
    iD1 = 1.0 / D1;
    uu1 = u[6] - pA1[5];
    ah_lane_rigid_apply_cj(cm1, ch1, cI1, c1, t6);
    w2c1 = ah_lane_dot_cj(W2, c1);
    u1c1 = ah_lane_dot_cj(U1, c1);
    gw = w2c1 * iD2;
    g = (uu1 - u1c1) * iD1;
    AH_UNROLL
    for (i = 0; i < 6; ++i) pa[i] = pA1[i] + t6[i] - W2[i] * gw + U1[i] * g;
    ah_lane_force_out(R1, p1, pa, t6);
    AH_UNROLL
    for (i = 0; i < 6; ++i) pA0[i] += t6[i];
    ah_lane_force_out(R1, p1, W2, W);
    ah_lane_force_out(R1, p1, U1, V);
    ah_lane_composite(m, 0, R1, p1, cm1, ch1, cI1, &cm0, ch0, cI0);

    /* base: (C0 - W W^T / D2 - V V^T / D1) a0 = -p^A_0 by the inversion lemma */
    im = 1.0 / cm0;
    {
        double hh = ch0[0] * ch0[0] + ch0[1] * ch0[1] + ch0[2] * ch0[2];
        int r, c;
        AH_UNROLL
        for (r = 0; r < 3; ++r)
            AH_UNROLL
            for (c = 0; c < 3; ++c) Ic[3 * r + c] = cI0[3 * r + c] + (ch0[r] * ch0[c] - (r == c ? hh : 0.0)) * im;
    }
    ic[0] = Ic[4] * Ic[8] - Ic[5] * Ic[7];
    ic[1] = Ic[2] * Ic[7] - Ic[1] * Ic[8];
    ic[2] = Ic[1] * Ic[5] - Ic[2] * Ic[4];
    ic[4] = Ic[0] * Ic[8] - Ic[2] * Ic[6];
    ic[5] = Ic[2] * Ic[3] - Ic[0] * Ic[5];
    ic[8] = Ic[0] * Ic[4] - Ic[1] * Ic[3];
    det = Ic[0] * ic[0] + Ic[1] * ic[1] + Ic[2] * ic[2]; /* row 0 of Ic times column 0 of adj(Ic) */
    piv = Ic[0] < ic[8] ? Ic[0] : ic[8];
    piv = piv < det ? piv : det;
    det = 1.0 / det;
    AH_UNROLL
    for (i = 0; i < 9; ++i) ic[i] *= det;
    ic[3] = ic[1];
    ic[6] = ic[2];
    ic[7] = ic[5];
    AH_UNROLL
    for (i = 0; i < 6; ++i) t6[i] = -pA0[i];
    ah_lane_rigid_solve(ch0, im, ic, t6, x);  /* C^-1 b */
    ah_lane_rigid_solve(ch0, im, ic, W, cw);  /* C^-1 W */
    ah_lane_rigid_solve(ch0, im, ic, V, cv);  /* C^-1 V */
    wcw = ah_lane_dot6(W, cw);
    wcv = ah_lane_dot6(W, cv);
    vcv = ah_lane_dot6(V, cv);
    s11 = D2 - wcw;
    s12 = -wcv;
    s22 = D1 - vcv;
    ds = s11 * s22 - s12 * s12;
    piv = piv < s11 ? piv : s11;
    piv = piv < ds ? piv : ds;
    piv = piv < D1 ? piv : D1;
    piv = piv < D2 ? piv : D2;
    {
        double yb0 = ah_lane_dot6(W, x), yb1 = ah_lane_dot6(V, x), ids = 1.0 / ds;
        double z0 = (s22 * yb0 - s12 * yb1) * ids, z1 = (s11 * yb1 - s12 * yb0) * ids;
        AH_UNROLL
        for (i = 0; i < 6; ++i) a0[i] = x[i] + cw[i] * z0 + cv[i] * z1;
        wa0 = yb0 + wcw * z0 + wcv * z1; /* W.a0 */
        va0 = yb1 + wcv * z0 + vcv * z1; /* V.a0 (V.C^-1 W = W.C^-1 V) */
    }

    /* pass 3 (outward): a' = X a + c, qdd = (u - U.a') / D, a = a' + S qdd, here as
     * U_1.a'_1 = V.a_0 + U_1.c_1 and U_2.a'_2 = W.a_0 + W_2.c_1 + W_2[5] qdd_1 + U_2.c_2 */
    qdd1 = (uu1 - (va0 + u1c1)) * iD1;
    qdd2 = (uu2 - (wa0 + w2c1 + W2[5] * qdd1 + u2c2)) * iD2;

    /* exit: gravity back, spatial -> classical acceleration of the base origin:
     * a_W = R (v_B_dot + omega x v_B) */
    gB[0] = -m->gravity * R[6];
    gB[1] = -m->gravity * R[7];
    gB[2] = -m->gravity * R[8];
    ah_lane_cross(v0 + 3, v0, wxv);
    AH_UNROLL
    for (i = 0; i < 3; ++i) lin[i] = a0[i] + gB[i] + wxv[i];
    ah_lane_mulv(R, lin, out);
    out[3] = a0[3];
    out[4] = a0[4];
    out[5] = a0[5];
    out[6] = qdd1;
    out[7] = qdd2;
    return piv;
}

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
