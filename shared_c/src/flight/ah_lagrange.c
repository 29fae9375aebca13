/* ah_lagrange.c — the thesis's Euler-Lagrange model (section 3.3), see ah_lagrange.h.
 *
 * How M = J^T M_L J (eq 3.59) is evaluated. With the thesis's J (eqs 3.48-3.50) and
 * M_L (eqs 3.54-3.56), body i contributes
 *     m_i Jt_i^T Jt_i + Jw_i^T Theta_i Jw_i,
 *     Jt_i = [ I3 | -2 R [c_i]x Xi^T | R Jt_i^L0 ]                  (eq 3.49)
 *     Jw_i = [ 0  | 2 q^T            | 0         ]  (row 0)         (eq 3.50)
 *            [ 0  | 2 Psi^T          | R Jw_i^L0 ]  (rows 1-3)
 *     Theta_i = diag(v, R Phi_i^L0 R^T)                              (eqs 3.55-3.56)
 * with c_i the CoM of body i and Phi_i^L0 its inertia, both in {L0}, R = R(q) the
 * quadratic form of eq 3.12 (sign fixed), Xi(q) of eq 3.15 and Psi(q) of eq 3.20.
 * Three identities of these polynomials, true for EVERY q != 0 (not only unit q),
 * with s = q^T q (R(q) = s Rot(q/|q|)):
 *     R^T R = s^2 I3          (q (x) p (x) q* scales by |q|^2)
 *     R Xi^T = s Psi^T        (both map q_dot to vec(q (x) vec(q* (x) q_dot) (x) q*))
 *     R [a]x = [R a]x R / s
 * turn the 21-row product into the same function of xi, evaluated in {L0}:
 *     M_rr = m I3,  M_rq = -2 R [sum m_i c_i]x Xi^T = -2 [R sum m_i c_i]x Psi^T,
 *     M_rt = R sum m_i Jt_i^L0
 *     M_qq = 4 s^2 Xi I_c Xi^T + 4 v N_B q q^T
 *     M_qt = 2 s^2 Xi (sum m_i [c_i]x Jt_i^L0 + s sum Phi_i^L0 Jw_i^L0)
 *     M_tt = s^2 (sum m_i Jt_i^T Jt_i + s^2 sum Jw_i^T Phi_i^L0 Jw_i)
 * (I_c: the composite inertia of the three bodies about the {L0} origin). Because
 * the identities hold off the unit sphere too, the partial derivatives dM/dq are
 * the thesis's own, not those of some other extension of M; tests/test_lagrange.py
 * checks M and dM against a literal J^T M_L J built from Pinocchio's kinematics.
 *
 * The derivatives: every quantity above is computed in forward-mode dual numbers
 * over the 6 coordinates M depends on (q and theta; M is independent of r_W, so
 * dM/dr_W = 0 exactly and needs no direction). The arm's {L0} sums carry only the
 * two theta directions, R, Xi, Psi and s only the four q directions; the mixed
 * products fill all six. Cost (x86-64, -O2, valgrind lackey): about 5,400
 * double-precision arithmetic operations for M with its 486 partial derivatives
 * (a few hundred of them are sign flips and moves counted by the tool), about
 * 8,300 for one ah_lagrange_fd. The thesis's symbolic M and C took 24,000 and
 * 249,000 operations. */
#include "aerohook/ah_lagrange.h"

#include <math.h>

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"
#include "ah_lagrange_dual.h"

/* Rotation part and origin of eq 3.31 at joint angle theta, which is direction dir
 * (the origin does not depend on theta). */
static void dh_dt(const ah_dh_row_t *row, double theta, int dir, lg_dt_t r[9], double pos[3])
{
    double ca = cos(row->alpha), sa = sin(row->alpha);
    double th = theta + row->theta_offset, c = cos(th), s = sin(th);
    lg_dt_t cd = tc(c), sd = tc(s);
    cd.d[dir] = -s;
    sd.d[dir] = c;
    r[0] = cd;              r[1] = tscale(sd, -1.0); r[2] = tc(0.0);
    r[3] = tscale(sd, ca);  r[4] = tscale(cd, ca);   r[5] = tc(-sa);
    r[6] = tscale(sd, sa);  r[7] = tscale(cd, sa);   r[8] = tc(ca);
    pos[0] = row->a;
    pos[1] = -row->d * sa;
    pos[2] = row->d * ca;
}

/* ------------------------------------------------------------------ the model */
/* Sums over the three bodies in {L0} (theta-only): everything M needs from the arm. */
typedef struct {
    lg_dt_t mc[3];   /* sum m_i c_i, first moment about the {L0} origin */
    lg_dt_t Ic[9];   /* sum Phi_i + m_i (|c_i|^2 I - c_i c_i^T): inertia about the {L0} origin */
    lg_dt_t Ka[6];   /* sum m_i [c_i]x Jt_i  (3x2) */
    lg_dt_t Kb[6];   /* sum Phi_i Jw_i       (3x2) */
    lg_dt_t mJt[6];  /* sum m_i Jt_i         (3x2) */
    lg_dt_t Ttt[4];  /* sum m_i Jt_i^T Jt_i  (2x2) */
    lg_dt_t Tww[4];  /* sum Jw_i^T Phi_i Jw_i (2x2) */
} lg_arm_t;

/* Manipulator kinematics in {L0}, eqs 3.31-3.38 (the DH table of docs/conventions.md), and the sums of
 * lg_arm_t. Body b (1, 2) moves with joints j < b; the velocity of its CoM about
 * joint j is z_j x (c_b - o_j) (eq 3.36b-c). */
static void lg_arm(const ah_vehicle_t *p, const double theta[2], lg_arm_t *a)
{
    lg_dt_t R01[9], R12[9], Rb[2][9], z[2][3], arm[3], c[3], Phi[9], Jt[6], Jw[6], PJw[6], cc;
    double p01[3], p12[3], c0[3], m0 = p->bodies[0].mass;
    int i, j, k, b;

    dh_dt(&p->dh[0], theta[0], 0, R01, p01);
    dh_dt(&p->dh[1], theta[1], 1, R12, p12);
    for (k = 0; k < 9; ++k) Rb[0][k] = R01[k];
    t3_mul(R01, R12, Rb[1]);
    for (k = 0; k < 3; ++k) {
        z[0][k] = R01[3 * k + 2];  /* joint axes, eq 3.34 */
        z[1][k] = Rb[1][3 * k + 2];
    }

    /* the base: constants */
    for (k = 0; k < 3; ++k) c0[k] = p->bodies[0].com[k];
    for (i = 0; i < 3; ++i) {
        a->mc[i] = tc(m0 * c0[i]);
        for (j = 0; j < 3; ++j)
            a->Ic[3 * i + j] = tc(p->bodies[0].inertia[3 * i + j] +
                                  m0 * ((i == j ? ah_v3_dot(c0, c0) : 0.0) - c0[i] * c0[j]));
    }
    for (k = 0; k < 6; ++k) { a->Ka[k] = tc(0.0); a->Kb[k] = tc(0.0); a->mJt[k] = tc(0.0); }
    for (k = 0; k < 4; ++k) { a->Ttt[k] = tc(0.0); a->Tww[k] = tc(0.0); }

    for (b = 1; b < 3; ++b) {
        const ah_body_t *body = &p->bodies[b];
        double m = body->mass;
        lg_dt_t rc[3];
        t3_mulv_c(Rb[b - 1], body->com, rc);             /* CoM from its own joint */
        /* arm[k] = c_b - o_1; joint 2's origin is o_1 + R01 p12 */
        if (b == 1) {
            for (k = 0; k < 3; ++k) arm[k] = rc[k];
        } else {
            lg_dt_t o12[3];
            t3_mulv_c(R01, p12, o12);
            for (k = 0; k < 3; ++k) arm[k] = tadd(o12[k], rc[k]);
        }
        for (k = 0; k < 3; ++k) c[k] = tadd(tc(p01[k]), arm[k]);
        /* Jacobians 3x2 row-major (eqs 3.35, 3.38); column j is zero for j >= b */
        for (k = 0; k < 6; ++k) { Jt[k] = tc(0.0); Jw[k] = tc(0.0); }
        {
            lg_dt_t col[3];
            t3_cross(z[0], arm, col);
            for (k = 0; k < 3; ++k) { Jt[2 * k] = col[k]; Jw[2 * k] = z[0][k]; }
            if (b == 2) {
                t3_cross(z[1], rc, col);
                for (k = 0; k < 3; ++k) { Jt[2 * k + 1] = col[k]; Jw[2 * k + 1] = z[1][k]; }
            }
        }
        t3_congruence(Rb[b - 1], body->inertia, Phi);    /* Phi_b in {L0} */

        cc = tmul(c[0], c[0]);
        tfma(&cc, c[1], c[1]);
        tfma(&cc, c[2], c[2]);
        for (i = 0; i < 3; ++i) {
            taxpy(&a->mc[i], m, c[i]);
            for (j = i; j < 3; ++j) {
                lg_dt_t t = tmul(c[i], c[j]);
                t = (i == j) ? tsub(cc, t) : tscale(t, -1.0);
                a->Ic[3 * i + j] = tadd(a->Ic[3 * i + j], tadd(Phi[3 * i + j], tscale(t, m)));
            }
        }
        for (j = 0; j < b; ++j) {
            lg_dt_t col[3], cx[3];
            for (i = 0; i < 3; ++i) col[i] = Jt[2 * i + j];
            t3_cross(c, col, cx);
            for (i = 0; i < 3; ++i) {
                lg_dt_t s = tc(0.0);
                taxpy(&a->Ka[2 * i + j], m, cx[i]);
                taxpy(&a->mJt[2 * i + j], m, col[i]);
                for (k = 0; k < 3; ++k) tfma(&s, Phi[3 * i + k], Jw[2 * k + j]);
                PJw[2 * i + j] = s;
                a->Kb[2 * i + j] = tadd(a->Kb[2 * i + j], s);
            }
        }
        for (i = 0; i < b; ++i)
            for (j = i; j < b; ++j) {
                lg_dt_t tt = tc(0.0), ww = tc(0.0);
                for (k = 0; k < 3; ++k) {
                    tfma(&tt, Jt[2 * k + i], Jt[2 * k + j]);
                    tfma(&ww, Jw[2 * k + i], PJw[2 * k + j]);
                }
                taxpy(&a->Ttt[2 * i + j], m, tt);
                a->Tww[2 * i + j] = tadd(a->Tww[2 * i + j], ww);
            }
    }
    /* mirror the symmetric sums */
    for (i = 0; i < 3; ++i)
        for (j = 0; j < i; ++j) a->Ic[3 * i + j] = a->Ic[3 * j + i];
    a->Ttt[2] = a->Ttt[1];
    a->Tww[2] = a->Tww[1];
}

typedef struct {
    double q[4];        /* unit quaternion of xi */
    double R[9];        /* R(q) */
    double mtot;        /* total mass */
    lg_dual_t M[81];    /* M(xi) with its derivatives along xi[3..8] */
    lg_dual_t epot_q;   /* E_pot minus the r_W part: gravity * (R sum m_i c_i)_z */
} lg_eval_t;

static int lg_check_state(const double xi[9], double q[4])
{
    int k;
    if (!ah_all_finite(xi, 9)) return AH_ERR_NONFINITE;
    for (k = 0; k < 4; ++k) q[k] = xi[3 + k];
    return ah_quat_normalize(q);
}

/* Evaluate M (with dM) and E_pot at xi: the blocks listed at the top of this file. */
static int lg_eval(const ah_vehicle_t *p, double v, const double xi[9], lg_eval_t *e)
{
    lg_arm_t arm;
    lg_dq_t qd[4], s, s2, R[9], Xi[12], Pt[12];
    lg_dual_t Rmc[3], K[6], tmp[12];
    int i, j, k, st;

    if (!p || !xi || !e) return AH_ERR_ARG;
    if (!isfinite(v)) return AH_ERR_NONFINITE;
    st = lg_check_state(xi, e->q);
    if (st != AH_OK) return st;
    lg_arm(p, xi + 7, &arm);
    e->mtot = ah_vehicle_total_mass(p);

    for (k = 0; k < 4; ++k) qd[k] = qvar(e->q[k], k);
    s = qmul(qd[0], qd[0]);
    for (k = 1; k < 4; ++k) s = qadd(s, qmul(qd[k], qd[k]));
    s2 = qmul(s, s);

    /* R(q), eq 3.12 with the sign fixed: (w^2 - |v|^2) I + 2 w [v]x + 2 v v^T */
    {
        lg_dq_t w = qd[0], x = qd[1], y = qd[2], z = qd[3];
        lg_dq_t ww = qmul(w, w), xx = qmul(x, x), yy = qmul(y, y), zz = qmul(z, z);
        lg_dq_t xy = qmul(x, y), xz = qmul(x, z), yz = qmul(y, z);
        lg_dq_t wx = qmul(w, x), wy = qmul(w, y), wz = qmul(w, z);
        lg_dq_t mx = qscale(x, -1.0), my = qscale(y, -1.0), mz = qscale(z, -1.0);
        R[0] = qsub(qadd(ww, xx), qadd(yy, zz));
        R[1] = qscale(qsub(xy, wz), 2.0);
        R[2] = qscale(qadd(xz, wy), 2.0);
        R[3] = qscale(qadd(xy, wz), 2.0);
        R[4] = qsub(qadd(ww, yy), qadd(xx, zz));
        R[5] = qscale(qsub(yz, wx), 2.0);
        R[6] = qscale(qsub(xz, wy), 2.0);
        R[7] = qscale(qadd(yz, wx), 2.0);
        R[8] = qsub(qadd(ww, zz), qadd(xx, yy));
        /* Xi(q) = [-v^T ; w I + [v]x] (eq 3.15), 4x3 */
        Xi[0] = mx; Xi[1] = my;  Xi[2] = mz;
        Xi[3] = w;  Xi[4] = mz;  Xi[5] = y;
        Xi[6] = z;  Xi[7] = w;   Xi[8] = mx;
        Xi[9] = my; Xi[10] = x;  Xi[11] = w;
        /* Psi(q)^T = [-v | w I + [v]x] (eq 3.20), 3x4 */
        Pt[0] = mx; Pt[1] = w;  Pt[2] = mz;  Pt[3] = y;
        Pt[4] = my; Pt[5] = z;  Pt[6] = w;   Pt[7] = mx;
        Pt[8] = mz; Pt[9] = my; Pt[10] = x;  Pt[11] = w;
    }
    for (k = 0; k < 9; ++k) e->R[k] = R[k].v;
    for (i = 0; i < 3; ++i) {                        /* R sum m_i c_i */
        Rmc[i] = dc(0.0);
        for (k = 0; k < 3; ++k) dfma_qt(&Rmc[i], R[3 * i + k], arm.mc[k]);
    }
    for (k = 0; k < 6; ++k) {                        /* Ka + s Kb */
        K[k] = dlift(arm.Ka[k]);
        dfma_qt(&K[k], s, arm.Kb[k]);
    }

    /* M_rr = m I3 */
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) e->M[9 * i + j] = dc(i == j ? e->mtot : 0.0);
    /* M_rq = -2 R [mc]x Xi^T = -2 [R mc]x Psi^T, by R [a]x = [R a]x R / s and R Xi^T = s Psi^T */
    for (j = 0; j < 4; ++j) {
        lg_dual_t t0 = dmul_qf(Pt[8 + j], Rmc[1]), t1 = dmul_qf(Pt[j], Rmc[2]), t2 = dmul_qf(Pt[4 + j], Rmc[0]);
        dfma_qf(&t0, qscale(Pt[4 + j], -1.0), Rmc[2]);
        dfma_qf(&t1, qscale(Pt[8 + j], -1.0), Rmc[0]);
        dfma_qf(&t2, qscale(Pt[j], -1.0), Rmc[1]);
        e->M[3 + j] = dscale(t0, -2.0);
        e->M[9 + 3 + j] = dscale(t1, -2.0);
        e->M[18 + 3 + j] = dscale(t2, -2.0);
    }
    /* M_rt = R sum m_i Jt_i */
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 2; ++j) {
            lg_dual_t t = dc(0.0);
            for (k = 0; k < 3; ++k) dfma_qt(&t, R[3 * i + k], arm.mJt[2 * k + j]);
            e->M[9 * i + 7 + j] = t;
        }
    /* M_qq = 4 s^2 Xi I_c Xi^T + 4 v N_B q q^T (the v entries of Theta_i, eq 3.55) */
    for (i = 0; i < 4; ++i)
        for (j = 0; j < 3; ++j) {
            lg_dual_t t = dc(0.0);
            for (k = 0; k < 3; ++k) dfma_qt(&t, Xi[3 * i + k], arm.Ic[3 * k + j]);
            tmp[3 * i + j] = t;
        }
    {
        lg_dq_t s2x4 = qscale(s2, 4.0);
        double vq = 4.0 * v * (double)AH_NUM_BODIES;
        for (i = 0; i < 4; ++i)
            for (j = i; j < 4; ++j) {
                lg_dual_t t = dmul_qf(Xi[3 * j], tmp[3 * i]);
                dfma_qf(&t, Xi[3 * j + 1], tmp[3 * i + 1]);
                dfma_qf(&t, Xi[3 * j + 2], tmp[3 * i + 2]);
                e->M[9 * (3 + i) + 3 + j] = dadd(dmul_qf(s2x4, t), dlift_q(qmul(qscale(qd[i], vq), qd[j])));
            }
    }
    /* M_qt = 2 s^2 Xi (Ka + s Kb) */
    {
        lg_dq_t s2x2 = qscale(s2, 2.0);
        for (i = 0; i < 4; ++i)
            for (j = 0; j < 2; ++j) {
                lg_dual_t t = dmul_qf(Xi[3 * i], K[j]);
                dfma_qf(&t, Xi[3 * i + 1], K[2 + j]);
                dfma_qf(&t, Xi[3 * i + 2], K[4 + j]);
                e->M[9 * (3 + i) + 7 + j] = dmul_qf(s2x2, t);
            }
    }
    /* M_tt = s^2 (Ttt + s^2 Tww) */
    for (i = 0; i < 2; ++i)
        for (j = i; j < 2; ++j) {
            lg_dual_t t = dlift(arm.Ttt[2 * i + j]);
            dfma_qt(&t, s2, arm.Tww[2 * i + j]);
            e->M[9 * (7 + i) + 7 + j] = dmul_qf(s2, t);
        }
    /* mirror the upper triangle */
    for (i = 0; i < 9; ++i)
        for (j = 0; j < i; ++j) e->M[9 * i + j] = e->M[9 * j + i];

    /* eq 3.53 in ENU: E_pot = gravity * sum m_i (r_W + R c_i)_z; this is the q, theta part */
    e->epot_q = dscale(Rmc[2], p->gravity);
    return AH_OK;
}

/* C of eq 3.60 with the Christoffel sign corrected:
 * C_ij = 1/2 sum_k (dM_ij/dxi_k + dM_ik/dxi_j - dM_jk/dxi_i) xi_dot_k */
static void lg_coriolis(const lg_eval_t *e, const double xd[9], double C[81])
{
    double Md[81], D[81]; /* Md = M_dot; D[9 j + i] = sum_k dM_ik/dxi_j xd_k */
    int i, j, k;
    for (i = 0; i < 81; ++i) {
        double t = 0.0;
        for (k = 0; k < LG_ND; ++k) t += e->M[i].d[k] * xd[3 + k];
        Md[i] = t;
    }
    for (j = 0; j < 9; ++j)
        for (i = 0; i < 9; ++i) {
            double t = 0.0;
            if (j >= 3)
                for (k = 0; k < 9; ++k) t += e->M[9 * i + k].d[j - 3] * xd[k];
            D[9 * j + i] = t;
        }
    for (i = 0; i < 9; ++i)
        for (j = 0; j < 9; ++j) C[9 * i + j] = 0.5 * (Md[9 * i + j] + D[9 * j + i] - D[9 * i + j]);
}

/* C xi_dot without forming C: eq 3.60 contracted with xi_dot once more,
 *   (C xi_dot)_i = sum_jk 1/2 (dM_ij/dxi_k + dM_ik/dxi_j - dM_jk/dxi_i) xi_dot_j xi_dot_k
 *                = (M_dot xi_dot)_i - 1/2 d(xi_dot^T M xi_dot)/dxi_i,
 * the same Christoffel symbols at half the work of lg_coriolis + a product. */
static void lg_coriolis_times(const lg_eval_t *e, const double xd[9], double h[9])
{
    double y[LG_ND][9]; /* y[k] = (dM/dxi_{3+k}) xi_dot */
    int i, j, k;
    for (k = 0; k < LG_ND; ++k)
        for (i = 0; i < 9; ++i) {
            double t = 0.0;
            for (j = 0; j < 9; ++j) t += e->M[9 * i + j].d[k] * xd[j];
            y[k][i] = t;
        }
    for (i = 0; i < 9; ++i) {
        double t = 0.0;
        for (k = 0; k < LG_ND; ++k) t += y[k][i] * xd[3 + k];
        h[i] = t;
    }
    for (k = 0; k < LG_ND; ++k) {
        double t = 0.0;
        for (i = 0; i < 9; ++i) t += y[k][i] * xd[i];
        h[3 + k] -= 0.5 * t;
    }
}

/* g = grad E_pot, eq 3.61 */
static void lg_gravity(const ah_vehicle_t *p, const lg_eval_t *e, double g[9])
{
    int k;
    g[0] = 0.0;
    g[1] = 0.0;
    g[2] = p->gravity * e->mtot;
    for (k = 0; k < LG_ND; ++k) g[3 + k] = e->epot_q.d[k];
}

/* Xi(q) w = q (x) [0, w] (eq 3.15) and Xi(q)^T p = vec(q* (x) p) */
static void lg_xi_mul(const double q[4], const double w[3], double out[4])
{
    out[0] = -(q[1] * w[0] + q[2] * w[1] + q[3] * w[2]);
    out[1] = q[0] * w[0] - q[3] * w[1] + q[2] * w[2];
    out[2] = q[3] * w[0] + q[0] * w[1] - q[1] * w[2];
    out[3] = -q[2] * w[0] + q[1] * w[1] + q[0] * w[2];
}

static void lg_xi_tmul(const double q[4], const double p4[4], double out[3])
{
    out[0] = -q[1] * p4[0] + q[0] * p4[1] + q[3] * p4[2] - q[2] * p4[3];
    out[1] = -q[2] * p4[0] - q[3] * p4[1] + q[0] * p4[2] + q[1] * p4[3];
    out[2] = -q[3] * p4[0] + q[2] * p4[1] - q[1] * p4[2] + q[0] * p4[3];
}

/* ------------------------------------------------------------------ public API */
int ah_lagrange_mass_deriv(const ah_vehicle_t *p, double v, const double xi[9], double M[81], double dM[729])
{
    lg_eval_t e;
    int i, k, st;
    if (!M || !dM) return AH_ERR_ARG;
    st = lg_eval(p, v, xi, &e);
    if (st != AH_OK) return st;
    for (i = 0; i < 81; ++i) {
        M[i] = e.M[i].v;
        for (k = 0; k < 3; ++k) dM[81 * k + i] = 0.0;
        for (k = 0; k < LG_ND; ++k) dM[81 * (3 + k) + i] = e.M[i].d[k];
    }
    return AH_OK;
}

int ah_lagrange_mass(const ah_vehicle_t *p, double v, const double xi[9], double M[81])
{
    return ah_lagrange_terms(p, v, xi, 0, M, 0, 0);
}

int ah_lagrange_terms(const ah_vehicle_t *p, double v, const double xi[9], const double xi_dot[9],
                      double M[81], double C[81], double g[9])
{
    lg_eval_t e;
    int i, st;
    if (C && !xi_dot) return AH_ERR_ARG;
    if (C && !ah_all_finite(xi_dot, 9)) return AH_ERR_NONFINITE;
    st = lg_eval(p, v, xi, &e);
    if (st != AH_OK) return st;
    if (M)
        for (i = 0; i < 81; ++i) M[i] = e.M[i].v;
    if (C) lg_coriolis(&e, xi_dot, C);
    if (g) lg_gravity(p, &e, g);
    return AH_OK;
}

int ah_lagrange_energy(const ah_vehicle_t *p, double v, const double xi[9], const double xi_dot[9],
                       double *e_kin, double *e_pot)
{
    lg_eval_t e;
    double t = 0.0;
    int i, j, st;
    if (!xi_dot || !e_kin || !e_pot) return AH_ERR_ARG;
    if (!ah_all_finite(xi_dot, 9)) return AH_ERR_NONFINITE;
    st = lg_eval(p, v, xi, &e);
    if (st != AH_OK) return st;
    for (i = 0; i < 9; ++i)
        for (j = 0; j < 9; ++j) t += xi_dot[i] * e.M[9 * i + j].v * xi_dot[j];
    *e_kin = 0.5 * t;                                               /* eq 3.52 */
    *e_pot = p->gravity * e.mtot * xi[2] + e.epot_q.v;              /* eq 3.53 */
    return AH_OK;
}

int ah_lagrange_force_map(const double xi[9], double MF[72])
{
    double q[4], R[9], e3[3], col[4];
    int i, j, st;
    if (!xi || !MF) return AH_ERR_ARG;
    st = lg_check_state(xi, q);
    if (st != AH_OK) return st;
    ah_quat_to_mat(q, R);
    for (i = 0; i < 72; ++i) MF[i] = 0.0;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) MF[8 * i + j] = R[3 * i + j];
    for (j = 0; j < 3; ++j) {                                       /* 2 Xi(q), eq 3.62 */
        e3[0] = e3[1] = e3[2] = 0.0;
        e3[j] = 2.0;
        lg_xi_mul(q, e3, col);
        for (i = 0; i < 4; ++i) MF[8 * (3 + i) + 3 + j] = col[i];
    }
    MF[8 * 7 + 6] = 1.0;
    MF[8 * 8 + 7] = 1.0;
    return AH_OK;
}

/* f_xi = M_F u_B (eq 3.64) */
static void lg_force(const lg_eval_t *e, const double u[8], double f[9])
{
    double fq[4];
    int i;
    ah_m3_mulv(e->R, u, f);
    lg_xi_mul(e->q, u + 3, fq);
    for (i = 0; i < 4; ++i) f[3 + i] = 2.0 * fq[i];
    f[7] = u[6];
    f[8] = u[7];
}

int ah_lagrange_fd(const ah_vehicle_t *p, double v, const double xi[9], const double xi_dot[9],
                   const double u_B[8], double xi_ddot[9])
{
    lg_eval_t e;
    double L[81], h[9], g[9], f[9], a[9], y[9], jp[9], lam, sc, ja, jd;
    int i, st;
    if (!xi_dot || !u_B || !xi_ddot) return AH_ERR_ARG;
    if (!(v > 0.0)) return isfinite(v) ? AH_ERR_ARG : AH_ERR_NONFINITE;
    if (!ah_all_finite(xi_dot, 9) || !ah_all_finite(u_B, 8)) return AH_ERR_NONFINITE;
    st = lg_eval(p, v, xi, &e);
    if (st != AH_OK) return st;
    lg_coriolis_times(&e, xi_dot, h);
    lg_gravity(p, &e, g);
    lg_force(&e, u_B, f);
    for (i = 0; i < 9; ++i) a[i] = f[i] - h[i] - g[i]; /* a = M^-1 (f_xi - C xi_dot - g), eq 3.71 */
    for (i = 0; i < 81; ++i) L[i] = e.M[i].v;
    st = ah_chol(L, 9);
    if (st != AH_OK) return st;
    (void)ah_chol_solve(L, 9, a, a);
    /* J_phi = d(q^T q - 1)/dxi = [0 0 0 2q^T 0 0] (eq 3.68-3.69), y = M^-1 J_phi^T */
    for (i = 0; i < 9; ++i) jp[i] = 0.0;
    for (i = 0; i < 4; ++i) jp[3 + i] = 2.0 * e.q[i];
    (void)ah_chol_solve(L, 9, jp, y);
    sc = 0.0;
    ja = 0.0;
    jd = 0.0;
    for (i = 0; i < 9; ++i) {
        sc += jp[i] * y[i];
        ja += jp[i] * a[i];
    }
    for (i = 3; i < 7; ++i) jd += 2.0 * xi_dot[i] * xi_dot[i]; /* J_phi_dot xi_dot */
    /* xi_ddot = P a + M^-1 J^T (J M^-1 J^T)^-1 (-J_dot xi_dot)   (eqs 3.78-3.79, 3.72)
     *         = a - y (J a + J_dot xi_dot) / (J y)                                    */
    lam = (ja + jd) / sc;
    for (i = 0; i < 9; ++i) xi_ddot[i] = a[i] - lam * y[i];
    return AH_OK;
}

int ah_lagrange_id(const ah_vehicle_t *p, double v, const double xi[9], const double xi_dot[9],
                   const double xi_ddot[9], double u_B[8])
{
    lg_eval_t e;
    double h[9], g[9], b[9], tq[3];
    int i, j, st;
    if (!xi_dot || !xi_ddot || !u_B) return AH_ERR_ARG;
    if (!ah_all_finite(xi_dot, 9) || !ah_all_finite(xi_ddot, 9)) return AH_ERR_NONFINITE;
    st = lg_eval(p, v, xi, &e);
    if (st != AH_OK) return st;
    lg_coriolis_times(&e, xi_dot, h);
    lg_gravity(p, &e, g);
    for (i = 0; i < 9; ++i) {          /* b = M xi_ddot + C xi_dot + g */
        double t = g[i] + h[i];
        for (j = 0; j < 9; ++j) t += e.M[9 * i + j].v * xi_ddot[j];
        b[i] = t;
    }
    /* eq 3.77: P_u (b - M_F u) = 0 <=> b - M_F u = J_phi^T lambda, P_u's null space being
     * span(J_phi^T). The columns of M_F and J_phi^T = 2 [0 q 0] are orthogonal for a unit
     * q (R orthonormal, Xi^T Xi = I, Xi^T q = 0), so the unique solution is
     * f_t = R^T b_r, tau_t = 1/2 Xi^T b_q, tau_J = b_theta, lambda = q . b_q / 2. */
    ah_m3_tmulv(e.R, b, u_B);
    lg_xi_tmul(e.q, b + 3, tq);
    for (i = 0; i < 3; ++i) u_B[3 + i] = 0.5 * tq[i];
    u_B[6] = b[7];
    u_B[7] = b[8];
    return AH_OK;
}
