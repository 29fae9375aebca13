/* ah_dyn_aba_t.h — internal: the straight-line ABA (with its helpers) written once for
 * any element type: ah_dyn_kernels.h instantiates it for double (the single call, the
 * simulated world's plant, the batch blocks), ah_dyn_vec_aba.h for GCC vectors of
 * doubles (four states at once). No include guard; the element-type macros are those
 * of ah_dyn_lane_t.h (whose helpers must be instantiated for the same type first) and
 *   AH_LT_M   the model's type: ah_dyn_model_t for double; for vectors a struct with
 *             the same fields as vectors (mass, mcom, inertia_o, joint_p, gravity), each
 *             model value in every element, so that both instances read m-> alike;
 *   AH_LT_ABA_COLS (optional) a statement-like macro (m, W2, &cm1, ch1, cI1, W, F1b, &cm0,
 *             ch0, cI0) that gives what pass 2 takes from the joint angles alone (the
 *             carried joint columns and the composite inertias) in place of the
 *             transforms below; ah_dyn_vec_aba.h has closed forms for them. */

AH_LANE_FN AH_LT_T AH_LT_FN(dot6)(const AH_LT_T a[6], const AH_LT_T b[6])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5];
}

/* the velocity-product term c = v x (S qd) of a revolute-z joint, S = e_6 (RBDA Table 7.1) */
AH_LANE_FN void AH_LT_FN(cj)(const AH_LT_T v[6], AH_LT_T qd, AH_LT_T c[6])
{
    c[0] = v[1] * qd;
    c[1] = -v[0] * qd;
    c[2] = AH_LT_C(0.0);
    c[3] = v[4] * qd;
    c[4] = -v[3] * qd;
    c[5] = AH_LT_C(0.0);
}

/* I e_6 for a rigid inertia: the force of a unit rotation about z, [-h x z; Io z] */
AH_LANE_FN void AH_LT_FN(rigid_e6)(const AH_LT_T h[3], const AH_LT_T Io[9], AH_LT_T o[6])
{
    o[0] = -h[1];
    o[1] = h[0];
    o[2] = AH_LT_C(0.0);
    o[3] = Io[2];
    o[4] = Io[5];
    o[5] = Io[8];
}

/* a . c for a velocity-product term c of ah_lane_cj (c[2] = c[5] = 0): the terms of
 * ah_lane_dot6 that are not exact zeros, in its order (so the same sum) */
AH_LANE_FN AH_LT_T AH_LT_FN(dot_cj)(const AH_LT_T a[6], const AH_LT_T c[6])
{
    return a[0] * c[0] + a[1] * c[1] + a[3] * c[3] + a[4] * c[4];
}

/* f = I c (ah_lane_rigid_apply) for a velocity-product term c of ah_lane_cj
 * (c[2] = c[5] = 0), without the products with those zeros */
AH_LANE_FN void AH_LT_FN(rigid_apply_cj)(AH_LT_T ms, const AH_LT_T h[3], const AH_LT_T Io[9], const AH_LT_T c[6],
                                       AH_LT_T f[6])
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
AH_LANE_FN void AH_LT_FN(rigid_solve)(const AH_LT_T h[3], AH_LT_T im, const AH_LT_T ic[9], const AH_LT_T b[6],
                                       AH_LT_T x[6])
{
    AH_LT_T t[3], r[3];
    AH_LT_FN(cross)(h, b, t);
    r[0] = b[3] - t[0] * im;
    r[1] = b[4] - t[1] * im;
    r[2] = b[5] - t[2] * im;
    AH_LT_FN(mulv)(ic, r, x + 3);
    AH_LT_FN(cross)(h, x + 3, t);
    x[0] = (b[0] + t[0]) * im;
    x[1] = (b[1] + t[1]) * im;
    x[2] = (b[2] + t[2]) * im;
}

/* (cm, ch, cI) = body k's rigid inertia plus a child's (cmc, chc, cIc) carried over
 * the joint (R, p): a composite rigid inertia, RBDA ch. 6 */
AH_LANE_FN void AH_LT_FN(composite)(const AH_LT_M *m, int k, const AH_LT_T R[9], const AH_LT_T p[3], AH_LT_T cmc,
                                  const AH_LT_T chc[3], const AH_LT_T cIc[9], AH_LT_T *cm, AH_LT_T ch[3], AH_LT_T cI[9])
{
    int i;
    *cm = m->mass[k];
    AH_UNROLL
    for (i = 0; i < 3; ++i) ch[i] = m->mcom[3 * k + i];
    AH_UNROLL
    for (i = 0; i < 9; ++i) cI[i] = m->inertia_o[9 * k + i];
    AH_LT_FN(rigid_out)(R, p, cmc, chc, cIc, cm, ch, cI);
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
AH_LANE_FN AH_LT_T AH_LT_FN(aba)(const AH_LT_M *m, const AH_LT_T R[9], const AH_LT_T Rj[18], const AH_LT_T nu[8],
                                 const AH_LT_T u[8], AH_LT_T out[8])
{
    const AH_LT_T *R1 = Rj, *R2 = Rj + 9, *p1 = m->joint_p, *p2 = m->joint_p + 3;
    const AH_LT_T *h2 = m->mcom + 6, *Io2 = m->inertia_o + 18;
    AH_LT_T v0[6], v1[6], v2[6], c1[6], c2[6], f[6], pA0[6], pA1[6], pA2[6], t6[6];
    AH_LT_T U2[6], U1[6], W2[6], W[6], V[6], pa[6], a0[6], x[6], cw[6], cv[6];
    AH_LT_T cm1, ch1[3], cI1[9], cm0, ch0[3], cI0[9];
    AH_LT_T D2, D1, iD2, iD1, uu2, uu1, g, gw, im, ic[9], Ic[9], det, s11, s12, s22, ds, piv, qdd1, qdd2;
    AH_LT_T u2c2, w2c1, u1c1, wcw, wcv, vcv, wa0, va0;
    AH_LT_T gB[3], lin[3], wxv[3];
    int i;

    /* pass 1 (outward): velocities, velocity products, bias forces p = v x* I v */
    AH_LT_FN(tmulv)(R, nu, v0); /* v_B = R^T v_W */
    v0[3] = nu[3];
    v0[4] = nu[4];
    v0[5] = nu[5];
    AH_LT_FN(motion_in)(R1, p1, v0, v1);
    v1[5] += nu[6];
    AH_LT_FN(cj)(v1, nu[6], c1);
    AH_LT_FN(motion_in)(R2, p2, v1, v2);
    v2[5] += nu[7];
    AH_LT_FN(cj)(v2, nu[7], c2);
    AH_LT_FN(rigid_apply)(m->mass[0], m->mcom, m->inertia_o, v0, f);
    AH_LT_FN(cross_force)(v0, f, pA0);
    AH_UNROLL
    for (i = 0; i < 6; ++i) pA0[i] -= u[i]; /* the rotor wrench acts on the base at the {B} origin */
    AH_LT_FN(rigid_apply)(m->mass[1], m->mcom + 3, m->inertia_o + 9, v1, f);
    AH_LT_FN(cross_force)(v1, f, pA1);
    AH_LT_FN(rigid_apply)(m->mass[2], h2, Io2, v2, f);
    AH_LT_FN(cross_force)(v2, f, pA2);

    /* pass 2 (inward), body 2: U = I^A S, D = S^T U, u = tau - S^T p^A,
     * p^a = p^A + I^a c + U u / D = p^A + I c + U (u - U.c) / D */
    AH_LT_FN(rigid_e6)(h2, Io2, U2);
    D2 = U2[5];
    iD2 = 1.0 / D2;
    uu2 = u[7] - pA2[5];
    AH_LT_FN(rigid_apply_cj)(m->mass[2], h2, Io2, c2, t6);
    u2c2 = AH_LT_FN(dot_cj)(U2, c2);
    g = (uu2 - u2c2) * iD2;
    AH_UNROLL
    for (i = 0; i < 6; ++i) pa[i] = pA2[i] + t6[i] + U2[i] * g;
    AH_LT_FN(force_out)(R2, p2, pa, t6);
    AH_UNROLL
    for (i = 0; i < 6; ++i) pA1[i] += t6[i];
#if defined(AH_LT_ABA_COLS) /* the vector instance: these from closed forms in the joint angles, V = F_1b here */
    AH_LT_ABA_COLS(m, W2, &cm1, ch1, cI1, W, V, &cm0, ch0, cI0);
#else
    AH_LT_FN(force_out)(R2, p2, U2, W2);
    AH_LT_FN(composite)(m, 1, R2, p2, m->mass[2], h2, Io2, &cm1, ch1, cI1);
#endif

    /* body 1: I^A_1 = C_1 - W2 W2^T / D2 */
    AH_LT_FN(rigid_e6)(ch1, cI1, U1);
    gw = W2[5] * iD2;
    AH_UNROLL
    for (i = 0; i < 6; ++i) U1[i] -= W2[i] * gw;
#if defined(AH_LT_ABA_COLS)
    AH_UNROLL
    for (i = 0; i < 6; ++i) V[i] -= W[i] * gw; /* X_1^T U_1 = X_1^T e6(C_1) - W gw */
#endif
    D1 = U1[5];
    iD1 = 1.0 / D1;
    uu1 = u[6] - pA1[5];
    AH_LT_FN(rigid_apply_cj)(cm1, ch1, cI1, c1, t6);
    w2c1 = AH_LT_FN(dot_cj)(W2, c1);
    u1c1 = AH_LT_FN(dot_cj)(U1, c1);
    gw = w2c1 * iD2;
    g = (uu1 - u1c1) * iD1;
    AH_UNROLL
    for (i = 0; i < 6; ++i) pa[i] = pA1[i] + t6[i] - W2[i] * gw + U1[i] * g;
    AH_LT_FN(force_out)(R1, p1, pa, t6);
    AH_UNROLL
    for (i = 0; i < 6; ++i) pA0[i] += t6[i];
#if !defined(AH_LT_ABA_COLS)
    AH_LT_FN(force_out)(R1, p1, W2, W);
    AH_LT_FN(force_out)(R1, p1, U1, V);
    AH_LT_FN(composite)(m, 0, R1, p1, cm1, ch1, cI1, &cm0, ch0, cI0);
#endif

    /* base: (C0 - W W^T / D2 - V V^T / D1) a0 = -p^A_0 by the inversion lemma */
    im = 1.0 / cm0;
    {
        AH_LT_T hh = ch0[0] * ch0[0] + ch0[1] * ch0[1] + ch0[2] * ch0[2];
        int r, c;
        AH_UNROLL
        for (r = 0; r < 3; ++r)
            AH_UNROLL
            for (c = 0; c < 3; ++c) Ic[3 * r + c] = cI0[3 * r + c] + (ch0[r] * ch0[c] - (r == c ? hh : AH_LT_C(0.0))) * im;
    }
    ic[0] = Ic[4] * Ic[8] - Ic[5] * Ic[7];
    ic[1] = Ic[2] * Ic[7] - Ic[1] * Ic[8];
    ic[2] = Ic[1] * Ic[5] - Ic[2] * Ic[4];
    ic[4] = Ic[0] * Ic[8] - Ic[2] * Ic[6];
    ic[5] = Ic[2] * Ic[3] - Ic[0] * Ic[5];
    ic[8] = Ic[0] * Ic[4] - Ic[1] * Ic[3];
    det = Ic[0] * ic[0] + Ic[1] * ic[1] + Ic[2] * ic[2]; /* row 0 of Ic times column 0 of adj(Ic) */
    piv = AH_LT_MIN(Ic[0], ic[8]);
    piv = AH_LT_MIN(piv, det);
    det = 1.0 / det;
    AH_UNROLL
    for (i = 0; i < 9; ++i) ic[i] *= det;
    ic[3] = ic[1];
    ic[6] = ic[2];
    ic[7] = ic[5];
    AH_UNROLL
    for (i = 0; i < 6; ++i) t6[i] = -pA0[i];
    AH_LT_FN(rigid_solve)(ch0, im, ic, t6, x);  /* C^-1 b */
    AH_LT_FN(rigid_solve)(ch0, im, ic, W, cw);  /* C^-1 W */
    AH_LT_FN(rigid_solve)(ch0, im, ic, V, cv);  /* C^-1 V */
    wcw = AH_LT_FN(dot6)(W, cw);
    wcv = AH_LT_FN(dot6)(W, cv);
    vcv = AH_LT_FN(dot6)(V, cv);
    s11 = D2 - wcw;
    s12 = -wcv;
    s22 = D1 - vcv;
    ds = s11 * s22 - s12 * s12;
    piv = AH_LT_MIN(piv, s11);
    piv = AH_LT_MIN(piv, ds);
    piv = AH_LT_MIN(piv, D1);
    piv = AH_LT_MIN(piv, D2);
    {
        AH_LT_T yb0 = AH_LT_FN(dot6)(W, x), yb1 = AH_LT_FN(dot6)(V, x), ids = 1.0 / ds;
        AH_LT_T z0 = (s22 * yb0 - s12 * yb1) * ids, z1 = (s11 * yb1 - s12 * yb0) * ids;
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
    AH_LT_FN(cross)(v0 + 3, v0, wxv);
    AH_UNROLL
    for (i = 0; i < 3; ++i) lin[i] = a0[i] + gB[i] + wxv[i];
    AH_LT_FN(mulv)(R, lin, out);
    out[3] = a0[3];
    out[4] = a0[4];
    out[5] = a0[5];
    out[6] = qdd1;
    out[7] = qdd2;
    return piv;
}

