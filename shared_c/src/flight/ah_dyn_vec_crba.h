/* ah_dyn_vec_crba.h — internal to ah_dyn_batch.c (x86-64 GCC only): the mass matrix of
 * ah_lane_crba (composite-rigid-body algorithm, RBDA ch. 6, Table 6.2, floating base
 * ch. 9; the nu mapping of ah_crba.c) on four states at once in the vector types of
 * ah_dyn_vec.h, transposed from registers straight into the rows, with what is the
 * same for every state computed once per batch.
 *
 * This tree is a base and two revolute-z joints, joint k turning by Rot_z(theta_k)
 * after its fixed rotation Q_k (R_j = Q_k Rot_z). The 8 x 8 in nu coordinates is
 *   [ m 1          -R [h_0]x     R F_1b,lin   R F_2c,lin ]
 *   [ ...          I_0c          F_1b,ang     F_2c,ang   ]
 *   [ ...          ...           C_1 zz       F_2b[5]    ]
 *   [ ...          ...           ...          I_2 zz     ]
 * with (m, h_0, I_0c) the composite inertia of all three bodies in {B}, C_1 that of
 * bodies 1 and 2 in {L1}, F the joint columns. The total mass, the zeros and I_2 zz are
 * constants of the model. What varies is built from the joint angles as follows.
 *  - Stage 2, in {L1}: carrying body 2 over R_2 = Q_2 Rot_z(theta_2), Rot_z A Rot_z^T
 *    of a symmetric A = [[a d e] [d b f] [e f g]] is
 *      xx, yy = (a + b)/2 +- ((a - b)/2 C - d S), xy = (a - b)/2 S + d C,
 *      xz = e c - f s, yz = e s + f c, zz = g     (c, s of theta, C, S of 2 theta),
 *    and the first-moment terms of the parallel-axis shift are linear in (1, c, s):
 *    every number of C_1 is one dot product with (1, C_2, S_2, c_2, s_2), and the
 *    joint-2 column F_2b = X_2^T F_2 one with (1, c_2, s_2). The coefficients are
 *    the model's (ah_v4_crba_setup).
 *  - Stage 1, into {B}: carried over R_1 = Q_1 Rot_z(theta_1), in the frame of Q_1
 *    first (p' = Q_1^T p_1; p x (Q u) = Q (p' x u)), then one constant congruence
 *    Q_1 J' Q_1^T on the six unique entries and Q_1 on the vectors.
 * Measured (GCC 12, AVX2): 351 vector arithmetic instructions per four states where the
 * vectorised lane kernel has 459, and 213 instructions per state in all against 385.
 * The single call (ah_crba.c) runs the textbook recursion; the two agree to rounding. */
#ifndef AH_DYN_VEC_CRBA_H
#define AH_DYN_VEC_CRBA_H

#include "ah_dyn_vec.h"

/* the unique entries of a symmetric 3 x 3, in this order: xx, yy, zz, xy, xz, yz */
static const int ah_crba_ui[6] = {0, 1, 2, 0, 0, 1}, ah_crba_uj[6] = {0, 1, 2, 1, 2, 2};

/* The model's constants of the kernel, as doubles (setup) and splatted (the loop): one
 * field list for both, so that the splat is a flat copy */
#define AH_CRBA_FIELDS(T)                                                                                    \
    struct {                                                                                                 \
        T h1[3][3];  /* C_1's first moment, component i = h1[i] . (1, c2, s2) */                            \
        T i1[6][5];  /* of C_1's rotational inertia: (xx + yy)/2 + 2 p'z hz, (xx - yy)/2, xy, xz, yz, zz,    \
                      * each . (1, C2, S2, c2, s2) */                                                       \
        T f2[6][3];  /* F_2b = X_2^T F_2, entry i = f2[i] . (1, c2, s2) */                                 \
        T q[9];      /* Q_1 */                                                                               \
        T pp[3];     /* p' = Q_1^T p_1 */                                                                    \
        T l[6][6];   /* unique entry u of Q_1 X Q_1^T = l[u] . the unique entries of X */                   \
        T i0[6];     /* I_0 + (m_1 + m_2) (|p_1|^2 1 - p_1 p_1^T): I_0c's constant part */                   \
        T h0[3];     /* h_0 + (m_1 + m_2) p_1: h_0's constant part */                                        \
        T cm0;       /* the total mass */                                                                    \
        T zz2;       /* I_2 zz: M[7][7] */                                                                   \
        T csum;      /* the sum of the upper triangle's constant entries (3 m + I_2 zz) */                   \
    }
typedef AH_CRBA_FIELDS(double) ah_crba_k1;
typedef AH_CRBA_FIELDS(ah_v4d) ah_v4_crba_k;

/* 2 (h . p) 1 - (h p^T + p h^T) (the first-moment terms of a parallel-axis shift,
 * ah_lane_rigid_out), added to the unique entries o */
AH_LANE_FN void ah_crba_tterm(const double h[3], const double p[3], double o[6])
{
    const double hp = h[0] * p[0] + h[1] * p[1] + h[2] * p[2];
    int u;
    for (u = 0; u < 6; ++u) {
        int i = ah_crba_ui[u], j = ah_crba_uj[u];
        o[u] += (i == j ? 2.0 * hp : 0.0) - (h[i] * p[j] + p[i] * h[j]);
    }
}

/* the unique entries of Q A Q^T, added to o */
AH_LANE_FN void ah_crba_cong(const double Q[9], const double A[9], double o[6])
{
    int u, k, l;
    for (u = 0; u < 6; ++u) {
        int i = ah_crba_ui[u], j = ah_crba_uj[u];
        double s = 0.0;
        for (k = 0; k < 3; ++k)
            for (l = 0; l < 3; ++l) s += Q[3 * i + k] * A[3 * k + l] * Q[3 * j + l];
        o[u] += s;
    }
}

/* The constants of the model's mass matrix (the derivation above) */
AH_LANE_FN void ah_v4_crba_setup(const ah_dyn_model_t *m, ah_v4_crba_k *K)
{
    const double *Q2 = m->joint_R + 9, *p2 = m->joint_p + 3, *I2 = m->inertia_o + 18, *h2 = m->mcom + 6;
    const double *Q1 = m->joint_R, *p1 = m->joint_p;
    const double a = I2[0], b = I2[4], g = I2[8], d = I2[1], e = I2[2], f = I2[5];
    const double cm1 = m->mass[1] + m->mass[2];
    /* Rot_z I_2 Rot_z^T on (1, C, S, c, s) */
    const double A[5][9] = {{0.5 * (a + b), 0, 0, 0, 0.5 * (a + b), 0, 0, 0, g},
                            {0.5 * (a - b), d, 0, d, -0.5 * (a - b), 0, 0, 0, 0},
                            {-d, 0.5 * (a - b), 0, 0.5 * (a - b), d, 0, 0, 0, 0},
                            {0, 0, e, 0, 0, f, e, f, 0},
                            {0, 0, -f, 0, 0, e, -f, e, 0}};
    /* Rot_z of body 2's first moment, of F_2's linear and angular parts on (1, c, s) */
    const double hz[3][3] = {{0, 0, h2[2]}, {h2[0], h2[1], 0}, {-h2[1], h2[0], 0}};
    const double fl[3][3] = {{0, 0, 0}, {-h2[1], h2[0], 0}, {-h2[0], -h2[1], 0}};
    const double fa[3][3] = {{0, 0, g}, {e, f, 0}, {-f, e, 0}};
    ah_crba_k1 c;
    double hb[3][3], X[5][6], lin[3], ang[3], t[3], pp2 = 0.0, p12 = 0.0;
    ah_v4d *out = &K->h1[0][0];
    int i, u, w, n;
    memset(&c, 0, sizeof c);
    for (i = 0; i < 3; ++i) {
        pp2 += p2[i] * p2[i];
        p12 += p1[i] * p1[i];
    }
    /* stage 2: C_1 = I_1 + X_2^T I_2 X_2 (ah_lane_rigid_out over R_2 = Q_2 Rot_z) */
    for (n = 0; n < 3; ++n) ah_lane_mulv(Q2, hz[n], hb[n]); /* R_2 h_2 on (1, c, s) */
    memset(X, 0, sizeof X);
    for (n = 0; n < 5; ++n) ah_crba_cong(Q2, A[n], X[n]);
    for (u = 0; u < 6; ++u) {
        int i1 = ah_crba_ui[u], j1 = ah_crba_uj[u];
        X[0][u] += m->inertia_o[9 + 3 * i1 + j1] + m->mass[2] * ((i1 == j1 ? pp2 : 0.0) - p2[i1] * p2[j1]);
    }
    ah_crba_tterm(hb[0], p2, X[0]);
    ah_crba_tterm(hb[1], p2, X[3]);
    ah_crba_tterm(hb[2], p2, X[4]);
    for (i = 0; i < 3; ++i) {
        c.h1[i][0] = m->mcom[3 + i] + hb[0][i] + m->mass[2] * p2[i];
        c.h1[i][1] = hb[1][i];
        c.h1[i][2] = hb[2][i];
    }
    ah_lane_tmulv(Q1, p1, c.pp);
    for (n = 0; n < 5; ++n) {
        double hzn = n == 0 ? c.h1[2][0] : n == 3 ? c.h1[2][1] : n == 4 ? c.h1[2][2] : 0.0;
        c.i1[0][n] = 0.5 * (X[n][0] + X[n][1]) + 2.0 * c.pp[2] * hzn;
        c.i1[1][n] = 0.5 * (X[n][0] - X[n][1]);
        c.i1[2][n] = X[n][3];
        c.i1[3][n] = X[n][4];
        c.i1[4][n] = X[n][5];
        c.i1[5][n] = X[n][2];
    }
    /* F_2b = X_2^T F_2 (ah_lane_force_out): f = R_2 f_2, n = R_2 n_2 + p_2 x f */
    for (n = 0; n < 3; ++n) {
        ah_lane_mulv(Q2, fl[n], lin);
        ah_lane_mulv(Q2, fa[n], ang);
        ah_lane_cross(p2, lin, t);
        for (i = 0; i < 3; ++i) {
            c.f2[i][n] = lin[i];
            c.f2[3 + i][n] = ang[i] + t[i];
        }
    }
    /* stage 1: the congruence by Q_1 on unique entries, C_0's constant parts */
    for (i = 0; i < 9; ++i) c.q[i] = Q1[i];
    for (u = 0; u < 6; ++u) {
        int i1 = ah_crba_ui[u], j1 = ah_crba_uj[u];
        for (w = 0; w < 6; ++w) {
            int k = ah_crba_ui[w], l = ah_crba_uj[w];
            c.l[u][w] = Q1[3 * i1 + k] * Q1[3 * j1 + l] + (k == l ? 0.0 : Q1[3 * i1 + l] * Q1[3 * j1 + k]);
        }
        c.i0[u] = m->inertia_o[3 * i1 + j1] + cm1 * ((i1 == j1 ? p12 : 0.0) - p1[i1] * p1[j1]);
    }
    for (i = 0; i < 3; ++i) c.h0[i] = m->mcom[i] + cm1 * p1[i];
    c.cm0 = m->mass[0] + cm1;
    c.zz2 = g;
    c.csum = 3.0 * c.cm0 + g;
    {
        const double *src = &c.h1[0][0];
        for (i = 0; i < (int)(sizeof c / sizeof(double)); ++i) out[i] = ah_v4_splat(src[i]);
    }
}

/* a . (1, C, S, c, s) and a . (1, c, s), a the model's coefficients */
AH_LANE_FN ah_v4d ah_v4_dot5(const ah_v4d a[5], ah_v4d C, ah_v4d S, ah_v4d c, ah_v4d s)
{
    return a[0] + C * a[1] + S * a[2] + c * a[3] + s * a[4];
}

AH_LANE_FN ah_v4d ah_v4_dot3(const ah_v4d a[3], ah_v4d c, ah_v4d s)
{
    return a[0] + c * a[1] + s * a[2];
}

/* o = Q v for the model's Q (9 splatted values) */
AH_LANE_FN void ah_v4_qmulv(const ah_v4d Q[9], ah_v4d v0, ah_v4d v1, ah_v4d v2, ah_v4d o[3])
{
    int i;
    AH_UNROLL
    for (i = 0; i < 3; ++i) o[i] = Q[3 * i] * v0 + Q[3 * i + 1] * v1 + Q[3 * i + 2] * v2;
}

/* The 64 values of four states into their rows d + 64 s (plain stores), a row of M at a
 * time from two transposes */
AH_LANE_FN void ah_v4_crba_store(const ah_v4d o[64], double *d)
{
    int i, s;
    AH_UNROLL
    for (i = 0; i < 64; i += 8) {
        ah_v4d a[4], b[4];
        ah_v4_transpose(o[i], o[i + 1], o[i + 2], o[i + 3], a);
        ah_v4_transpose(o[i + 4], o[i + 5], o[i + 6], o[i + 7], b);
        AH_UNROLL
        for (s = 0; s < 4; ++s) {
            memcpy(d + 64 * s + i, &a[s], sizeof a[s]);
            memcpy(d + 64 * s + i + 4, &b[s], sizeof b[s]);
        }
    }
}

/* What the mass matrix (and the vector ABA, ah_dyn_vec_aba.h) takes from the joint
 * angles alone, from their cosines and sines (the derivation at the top): C_1 (y: sA,
 * dif, xy, xz, yz, zz of its inertia, sA with 2 p'_z h_z added; h its first moment, in
 * {L1}), F_2b = X_2^T F_2 (f2, in {L1}); in {B}: I_0c's unique entries (i0c), h_0
 * (ch0), the joint columns F_1b (f1) and F_2c (f2c) */
typedef struct {
    ah_v4d y[6], h[3], f2[6], i0c[6], ch0[3], f1[6], f2c[6];
} ah_v4_crba_cols_t;

AH_LANE_FN void ah_v4_crba_cols(const ah_v4_crba_k *K, ah_v4d c1, ah_v4d s1, ah_v4d c2, ah_v4d s2,
                                ah_v4_crba_cols_t *b)
{
    ah_v4d C1, S1, C2, S2, v[3], t, Jxy, Jxz, Jyz, G[3], Jp[6], ul[3], ua[3];
    ah_v4d *y = b->y, *h = b->h, *f2 = b->f2;
    int i, j;
    /* stage 2: C_1, F_2b */
    C2 = c2 * c2 - s2 * s2;
    S2 = (c2 + c2) * s2;
    AH_UNROLL
    for (i = 0; i < 6; ++i) y[i] = ah_v4_dot5(K->i1[i], C2, S2, c2, s2);
    AH_UNROLL
    for (i = 0; i < 3; ++i) h[i] = ah_v4_dot3(K->h1[i], c2, s2);
    AH_UNROLL
    for (i = 0; i < 6; ++i) f2[i] = ah_v4_dot3(K->f2[i], c2, s2);
    /* stage 1, in Q_1's frame: v = Rot_z h, J = Rot_z C_1 Rot_z^T, J' = J + the h terms */
    C1 = c1 * c1 - s1 * s1;
    S1 = (c1 + c1) * s1;
    v[0] = c1 * h[0] - s1 * h[1];
    v[1] = s1 * h[0] + c1 * h[1];
    v[2] = h[2];
    t = y[1] * C1 - y[2] * S1;
    Jxy = y[1] * S1 + y[2] * C1;
    Jxz = c1 * y[3] - s1 * y[4];
    Jyz = s1 * y[3] + c1 * y[4];
    G[0] = Jxz - K->pp[2] * v[0]; /* Rot_z F_1,ang + p' x Rot_z F_1,lin */
    G[1] = Jyz - K->pp[2] * v[1];
    G[2] = y[5] + K->pp[0] * v[0] + K->pp[1] * v[1];
    Jp[0] = y[0] + t + 2.0 * K->pp[1] * v[1];
    Jp[1] = y[0] - t + 2.0 * K->pp[0] * v[0];
    Jp[2] = 2.0 * G[2] - y[5];
    Jp[3] = Jxy - (K->pp[1] * v[0] + K->pp[0] * v[1]);
    Jp[4] = G[0] - K->pp[0] * v[2];
    Jp[5] = G[1] - K->pp[1] * v[2];
    /* into {B}: I_0c = const + Q_1 J' Q_1^T, h_0 = const + Q_1 v, the joint columns */
    AH_UNROLL
    for (i = 0; i < 6; ++i) {
        ah_v4d a = K->i0[i];
        AH_UNROLL
        for (j = 0; j < 6; ++j) a += K->l[i][j] * Jp[j];
        b->i0c[i] = a;
    }
    ah_v4_qmulv(K->q, v[0], v[1], v[2], b->ch0);
    AH_UNROLL
    for (i = 0; i < 3; ++i) {
        b->ch0[i] += K->h0[i];
        b->f1[i] = K->q[3 * i + 1] * v[0] - K->q[3 * i] * v[1]; /* Q_1 Rot_z [-h1, h0, 0] */
    }
    ah_v4_qmulv(K->q, G[0], G[1], G[2], b->f1 + 3);
    ul[0] = c1 * f2[0] - s1 * f2[1]; /* Rot_z F_2b */
    ul[1] = s1 * f2[0] + c1 * f2[1];
    ul[2] = f2[2];
    ua[0] = c1 * f2[3] - s1 * f2[4] + (K->pp[1] * ul[2] - K->pp[2] * ul[1]);
    ua[1] = s1 * f2[3] + c1 * f2[4] + (K->pp[2] * ul[0] - K->pp[0] * ul[2]);
    ua[2] = f2[5] + (K->pp[0] * ul[1] - K->pp[1] * ul[0]);
    ah_v4_qmulv(K->q, ul[0], ul[1], ul[2], b->f2c);
    ah_v4_qmulv(K->q, ua[0], ua[1], ua[2], b->f2c + 3);
}

/* M of states 0 .. 3 of xi (rows of 9) into their rows of M (64 each); returns the
 * states' soundness, bit s for state s: xi finite and in range for the poses (ah_v4_xi,
 * ah_v4_pose) and the upper triangle finite (nonfinite_sym8 of ah_dyn_batch.c). The
 * rows go to M when all four are sound, else to spare (4 x 64), with no branch. stream:
 * through a 64-byte aligned scratch and ah_v4_stream_rows (M and spare 16-byte aligned),
 * to M or spare alike (as ah_v4_frames: so that no arithmetic sinks into a branch); a
 * row of M streamed from the kernel's stores straddles two lines where M is 16 and not
 * 64-byte aligned, and the partly written lines cost what the streaming saved. */
AH_LANE_FN int ah_v4_crba(const ah_dyn_model_t *m, const ah_v4_crba_k *K, const double *xi, double *M,
                          double *spare, int stream)
{
    const ah_v4d zero = {0.0, 0.0, 0.0, 0.0};
    ah_v4d x[9], R[9], Rj[18], o[64], sum[4], c1, s1, c2, s2, t;
    ah_v4_crba_cols_t b;
    const ah_v4d *y = b.y, *f2 = b.f2, *ch0 = b.ch0, *F1l = b.f1, *F1a = b.f1 + 3, *F2l = b.f2c, *F2a = b.f2c + 3;
    ah_v4i ok;
    int i, j, all;
    double rows[4 * 64] __attribute__((aligned(64)));
    ok = ah_v4_xi(xi, x) & ah_v4_pose(m, x, R, Rj);
    ah_v4_sincos(x[7], &c1, &s1); /* the same expressions as in ah_v4_pose: computed once */
    ah_v4_sincos(x[8], &c2, &s2);
    ah_v4_crba_cols(K, c1, s1, c2, s2, &b);
    AH_UNROLL
    for (i = 0; i < 6; ++i) o[8 * (3 + ah_crba_ui[i]) + 3 + ah_crba_uj[i]] = b.i0c[i];
    /* the rows of the base: [m 1, -R [h_0]x, R F_1b,lin, R F_2c,lin] */
    AH_UNROLL
    for (i = 0; i < 3; ++i) {
        const ah_v4d *r = R + 3 * i;
        AH_UNROLL
        for (j = 0; j < 3; ++j) o[8 * i + j] = i == j ? K->cm0 : zero;
        o[8 * i + 3] = ch0[1] * r[2] - ch0[2] * r[1];
        o[8 * i + 4] = ch0[2] * r[0] - ch0[0] * r[2];
        o[8 * i + 5] = ch0[0] * r[1] - ch0[1] * r[0];
        o[8 * i + 6] = r[0] * F1l[0] + r[1] * F1l[1] + r[2] * F1l[2];
        o[8 * i + 7] = r[0] * F2l[0] + r[1] * F2l[1] + r[2] * F2l[2];
        o[8 * (3 + i) + 6] = F1a[i];
        o[8 * (3 + i) + 7] = F2a[i];
    }
    o[8 * 6 + 6] = y[5];
    o[8 * 6 + 7] = f2[5];
    o[8 * 7 + 7] = K->zz2;
    /* the finiteness test over the upper triangle (its constants summed once), and the
     * lower triangle mirrored */
    sum[0] = K->csum;
    sum[1] = sum[2] = sum[3] = zero;
    AH_UNROLL
    for (i = 0; i < 8; ++i)
        AH_UNROLL
        for (j = i; j < 8; ++j) {
            if ((i >= 3 || j >= 3) && i + j < 14) sum[j & 3] += o[8 * i + j];
            o[8 * j + i] = o[8 * i + j];
        }
    t = (sum[0] + sum[1]) + (sum[2] + sum[3]);
    ok &= (t - t) == 0.0;
    all = ah_v4_all(ok);
    ah_v4_crba_store(o, stream ? rows : all ? M : spare);
    if (stream) ah_v4_stream_rows(rows, all ? M : spare, 4 * 64);
    return (int)((ok[0] & 1) | (ok[1] & 2) | (ok[2] & 4) | (ok[3] & 8));
}

/* Rows 0 .. n - 1 of xi in groups of four through ah_v4_crba into their rows of M. Stops
 * at the first group with an unsound state, or at the last n mod 4 rows (computed on a
 * group of four padded with its first row), and leaves that group's rows in g (4 x 64)
 * and their soundness in *ok (bit l for row l). Returns the rows written to M. Every row
 * comes out of the same code, so its bits do not depend on where it falls. */
AH_LANE_FN long ah_v4_crba_rows(const ah_dyn_model_t *m, long n, const double *xi, double *M, double *g, int *ok,
                                int stream)
{
    ah_v4_crba_k K;
    double pad[4 * AH_NQ];
    long k;
    ah_v4_crba_setup(m, &K);
    for (k = 0; k < n; k += 4) {
        const double *x = xi + AH_NQ * k;
        double *dst = M + 64 * k;
        if (n - k < 4) {
            int l;
            for (l = 0; l < 4; ++l) memcpy(pad + AH_NQ * l, x + AH_NQ * (l < n - k ? l : 0), sizeof(double) * AH_NQ);
            x = pad;
            dst = g;
        }
        *ok = ah_v4_crba(m, &K, x, dst, g, stream);
        if (*ok != 15 || dst == g) break;
    }
    return k;
}

/* ah_v4_crba_rows' one instance (not inlined: the direct path and the group function
 * below both call it, so every row comes from the same code; AH_DYN_CLONES: ah_dyn_batch.c) */
__attribute__((noinline)) AH_DYN_CLONES static long ah_v4_crba_groups(const ah_dyn_model_t *mp, long n,
                                                                      const double *xi, double *restrict M,
                                                                      double *restrict g, int *ok, int stream)
{
    const ah_dyn_model_t m = *mp; /* local: no store into M can alias it */
    return ah_v4_crba_rows(&m, n, xi, M, g, ok, stream);
}

/* The direct path: the rows of n up to the first group with an unsound state, or up to
 * the last n mod 4; streaming stores when stream (stream_out of ah_dyn_batch.c, whose run
 * then fences them) */
static long ah_v4_crba_direct(const ah_dyn_model_t *m, long n, const double *xi, double *restrict M, int stream)
{
    double g[4 * 64] __attribute__((aligned(64))); /* spare: streamed to when stream */
    int ok;
    if (n < 4) return 0;
    return ah_v4_crba_groups(m, n - n % 4, xi, M, g, &ok, stream);
}

/* n <= 4 rows (a tail or a group with an unsound state) through the same kernel into a
 * lane block of ah_dyn_batch.c: the upper triangle of row l at s[j * lanes + l], flag[l]
 * 0 for a sound row, else NaN (the single call then redoes it) */
static void ah_v4_crba_group(const ah_dyn_model_t *m, int n, const double *xi, double *restrict s,
                             double *restrict flag, int lanes)
{
    double rows[4 * 64], g[4 * 64];
    const double *src;
    int ok, l, j;
    src = ah_v4_crba_groups(m, n, xi, rows, g, &ok, 0) == n ? rows : g;
    for (l = 0; l < n; ++l) {
        flag[l] = (ok >> l & 1) ? 0.0 : NAN;
        for (j = 0; j < 64; ++j)
            if ((j & 7) >= (j >> 3)) s[j * lanes + l] = src[64 * l + j];
    }
}

#endif /* AH_DYN_VEC_CRBA_H */
