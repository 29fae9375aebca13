/* ah_dyn_model.c — the precomputed dynamics model, per-call poses, the spatial
 * helpers of ah_spatial.h and the nu <-> xi_dot conversions. */
#include "ah_spatial.h"

#include <math.h>

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

int ah_dyn_model_from_vehicle(const ah_vehicle_t *p, ah_dyn_model_t *m)
{
    ah_dyn_model_t out;
    double t[16];
    int k, i;
    if (!p || !m) return AH_ERR_ARG;
    if (!isfinite(p->gravity)) return AH_ERR_NONFINITE;
    out.gravity = p->gravity;
    for (k = 0; k < AH_NUM_BODIES; ++k) {
        const ah_body_t *b = &p->bodies[k];
        double c2;
        if (!isfinite(b->mass) || !ah_all_finite(b->com, 3) || !ah_all_finite(b->inertia, 9))
            return AH_ERR_NONFINITE;
        if (!(b->mass > 0.0)) return AH_ERR_RANGE;
        out.mass[k] = b->mass;
        for (i = 0; i < 3; ++i) out.mcom[3 * k + i] = b->mass * b->com[i];
        /* parallel-axis theorem: I_o = I_c + m (|c|^2 1 - c c^T) */
        c2 = ah_v3_dot(b->com, b->com);
        for (i = 0; i < 9; ++i) {
            int r = i / 3, c = i % 3;
            out.inertia_o[9 * k + i] = b->inertia[i] + b->mass * ((r == c ? c2 : 0.0) - b->com[r] * b->com[c]);
        }
    }
    for (k = 0; k < AH_NUM_DH; ++k) {
        const ah_dh_row_t *row = &p->dh[k];
        if (!isfinite(row->alpha) || !isfinite(row->a) || !isfinite(row->d) || !isfinite(row->theta_offset))
            return AH_ERR_NONFINITE;
        /* eq 3.31 at theta = 0 is Rot_x(alpha) Trans_x(a) Trans_z(d) Rot_z(offset):
         * Rot_z and Trans_z commute, so T(theta) = T(0) Rot_z(theta). */
        ah_dh_transform(row, 0.0, t);
        for (i = 0; i < 9; ++i) {
            double v = t[4 * (i / 3) + i % 3];
            if (k < AH_NUM_JOINTS) out.joint_R[9 * k + i] = v;
            else out.hook_R[i] = v;
        }
        for (i = 0; i < 3; ++i) {
            if (k < AH_NUM_JOINTS) out.joint_p[3 * k + i] = t[4 * i + 3];
            else out.hook_p[i] = t[4 * i + 3];
        }
    }
    *m = out;
    return AH_OK;
}

int ah_dyn_pose(const ah_dyn_model_t *m, const double xi[9], ah_dyn_pose_t *ps)
{
    double q[4];
    int k, i, st;
    if (!ah_all_finite(xi, 9)) return AH_ERR_NONFINITE;
    for (i = 0; i < 4; ++i) q[i] = xi[3 + i];
    st = ah_quat_normalize(q);
    if (st != AH_OK) return st;
    ah_quat_to_mat(q, ps->R);
    for (k = 0; k < AH_NUM_JOINTS; ++k) {
        const double *F = m->joint_R + 9 * k;
        double *Rj = ps->Rj + 9 * k;
        double c = cos(xi[7 + k]), s = sin(xi[7 + k]);
        /* R_fix Rot_z(theta): columns 0 and 1 rotate, column 2 stays */
        for (i = 0; i < 3; ++i) {
            Rj[3 * i + 0] = c * F[3 * i + 0] + s * F[3 * i + 1];
            Rj[3 * i + 1] = -s * F[3 * i + 0] + c * F[3 * i + 1];
            Rj[3 * i + 2] = F[3 * i + 2];
        }
        for (i = 0; i < 3; ++i) ps->pj[3 * k + i] = m->joint_p[3 * k + i];
    }
    return AH_OK;
}

void ah_dyn_body_inertia6(const ah_dyn_model_t *m, int k, double I[36])
{
    const double *h = m->mcom + 3 * k, *Io = m->inertia_o + 9 * k;
    double ms = m->mass[k];
    int i, j;
    /* [[m 1, -[h]x], [[h]x, I_o]] */
    double hx[9];
    ah_m3_skew(h, hx);
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) {
            I[6 * i + j] = (i == j) ? ms : 0.0;
            I[6 * i + j + 3] = -hx[3 * i + j];
            I[6 * (i + 3) + j] = hx[3 * i + j];
            I[6 * (i + 3) + j + 3] = Io[3 * i + j];
        }
}

void ah_dyn_body_apply(const ah_dyn_model_t *m, int k, const double v[6], double f[6])
{
    const double *h = m->mcom + 3 * k, *Io = m->inertia_o + 9 * k;
    double ms = m->mass[k], hw[3], hv[3];
    int i;
    /* f = m v - h x omega,  n = I_o omega + h x v */
    ah_v3_cross(h, v + 3, hw);
    ah_v3_cross(h, v, hv);
    for (i = 0; i < 3; ++i) {
        f[i] = ms * v[i] - hw[i];
        f[3 + i] = Io[3 * i] * v[3] + Io[3 * i + 1] * v[4] + Io[3 * i + 2] * v[5] + hv[i];
    }
}

void ah_dyn_motion_to_child(const double R[9], const double p[3], const double mp[6], double mc[6])
{
    double wp[3], t[3];
    ah_v3_cross(mp + 3, p, wp);
    ah_v3_add(mp, wp, t);
    ah_m3_tmulv(R, t, mc);
    ah_m3_tmulv(R, mp + 3, mc + 3);
}

void ah_dyn_force_to_parent_add(const double R[9], const double p[3], const double fc[6], double fp[6])
{
    double f[3], n[3], pf[3];
    int i;
    ah_m3_mulv(R, fc, f);
    ah_m3_mulv(R, fc + 3, n);
    ah_v3_cross(p, f, pf);
    for (i = 0; i < 3; ++i) {
        fp[i] += f[i];
        fp[3 + i] += n[i] + pf[i];
    }
}

/* Local 3x3 kernels for the hot path below, written out: static and loop-free, so
 * they inline and unroll even at -Os (the target build); ah_math's live in another
 * translation unit. */
static void mul3(const double a[9], const double b[9], double out[9])
{
    out[0] = a[0] * b[0] + a[1] * b[3] + a[2] * b[6];
    out[1] = a[0] * b[1] + a[1] * b[4] + a[2] * b[7];
    out[2] = a[0] * b[2] + a[1] * b[5] + a[2] * b[8];
    out[3] = a[3] * b[0] + a[4] * b[3] + a[5] * b[6];
    out[4] = a[3] * b[1] + a[4] * b[4] + a[5] * b[7];
    out[5] = a[3] * b[2] + a[4] * b[5] + a[5] * b[8];
    out[6] = a[6] * b[0] + a[7] * b[3] + a[8] * b[6];
    out[7] = a[6] * b[1] + a[7] * b[4] + a[8] * b[7];
    out[8] = a[6] * b[2] + a[7] * b[5] + a[8] * b[8];
}

/* out = t r^T where t = r S with S symmetric: the result is symmetric, so one
 * triangle is computed and mirrored */
static void mul3_bt_sym(const double t[9], const double r[9], double out[9])
{
    out[0] = t[0] * r[0] + t[1] * r[1] + t[2] * r[2];
    out[1] = out[3] = t[0] * r[3] + t[1] * r[4] + t[2] * r[5];
    out[2] = out[6] = t[0] * r[6] + t[1] * r[7] + t[2] * r[8];
    out[4] = t[3] * r[3] + t[4] * r[4] + t[5] * r[5];
    out[5] = out[7] = t[3] * r[6] + t[4] * r[7] + t[5] * r[8];
    out[8] = t[6] * r[6] + t[7] * r[7] + t[8] * r[8];
}

/* out = a b^T: mul3 of a and the transpose (the same products, summed in the same order) */
static void mul3_bt(const double a[9], const double b[9], double out[9])
{
    const double bt[9] = {b[0], b[3], b[6], b[1], b[4], b[7], b[2], b[5], b[8]};
    mul3(a, bt, out);
}

void ah_dyn_inertia_to_parent_add(const double R[9], const double p[3], const double Ic[36], double Ip[36])
{
    /* X = Rb^T T with Rb = blockdiag(R, R), T = [[1, -P], [0, 1]], P = [p]x, so
     * X^T Ic X = T^T I' T with I' = Rb Ic Rb^T = [[A, B], [B^T, C]]:
     *   [[A, B - A P], [P A + B^T, C + P (B - A P) - B^T P]]. */
    double blk[9], t[9], A[9], B[9], C[9], BmAP[9], BtP[9], PBmAP[9];
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) blk[3 * i + j] = Ic[6 * i + j];
    mul3(R, blk, t);
    mul3_bt_sym(t, R, A);
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) blk[3 * i + j] = Ic[6 * i + j + 3];
    mul3(R, blk, t);
    mul3_bt(t, R, B);
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) blk[3 * i + j] = Ic[6 * (i + 3) + j + 3];
    mul3(R, blk, t);
    mul3_bt_sym(t, R, C);
    /* M P for the skew P = [p]x: column j of M P is M (e_j x ... ); written out:
     * (M P)_{i0} = M_i1 p2 - M_i2 p1, (M P)_{i1} = M_i2 p0 - M_i0 p2, (M P)_{i2} = M_i0 p1 - M_i1 p0 */
    for (i = 0; i < 3; ++i) {
        const double *a = A + 3 * i;
        BmAP[3 * i + 0] = B[3 * i + 0] - (a[1] * p[2] - a[2] * p[1]);
        BmAP[3 * i + 1] = B[3 * i + 1] - (a[2] * p[0] - a[0] * p[2]);
        BmAP[3 * i + 2] = B[3 * i + 2] - (a[0] * p[1] - a[1] * p[0]);
    }
    /* B^T P: (B^T P)_{ij} = sum_k B_ki P_kj */
    for (i = 0; i < 3; ++i) {
        double b0 = B[i], b1 = B[3 + i], b2 = B[6 + i]; /* column i of B */
        BtP[3 * i + 0] = b1 * p[2] - b2 * p[1];
        BtP[3 * i + 1] = b2 * p[0] - b0 * p[2];
        BtP[3 * i + 2] = b0 * p[1] - b1 * p[0];
    }
    /* P N: row i of P N is p x (column of N) ... (P N)_{0j} = -p2 N_1j + p1 N_2j, etc. */
    for (j = 0; j < 3; ++j) {
        double n0 = BmAP[j], n1 = BmAP[3 + j], n2 = BmAP[6 + j];
        PBmAP[j] = p[1] * n2 - p[2] * n1;
        PBmAP[3 + j] = p[2] * n0 - p[0] * n2;
        PBmAP[6 + j] = p[0] * n1 - p[1] * n0;
    }
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) {
            Ip[6 * i + j] += A[3 * i + j];
            Ip[6 * i + j + 3] += BmAP[3 * i + j];
            Ip[6 * (j + 3) + i] += BmAP[3 * i + j]; /* the lower-left block is its transpose */
            Ip[6 * (i + 3) + j + 3] += C[3 * i + j] + PBmAP[3 * i + j] - BtP[3 * i + j];
        }
}

void ah_dyn_rigid_to_parent_add(const double R[9], const double p[3], double m, const double h[3], const double I[9],
                                double *mp, double hp[3], double Ip[9])
{
    double t[9], rir[9], hr[3], hp_dot = 0.0, p2 = 0.0;
    int i, j;
    mul3(R, I, t);
    mul3_bt_sym(t, R, rir);
    for (i = 0; i < 3; ++i) {
        hr[i] = R[3 * i] * h[0] + R[3 * i + 1] * h[1] + R[3 * i + 2] * h[2];
        hp_dot += hr[i] * p[i];
        p2 += p[i] * p[i];
    }
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) {
            double diag = (i == j) ? 2.0 * hp_dot + m * p2 : 0.0;
            Ip[3 * i + j] += rir[3 * i + j] + diag - (hr[i] * p[j] + p[i] * hr[j]) - m * p[i] * p[j];
        }
    for (i = 0; i < 3; ++i) hp[i] += hr[i] + m * p[i];
    *mp += m;
}

void ah_dyn_cross_force(const double v[6], const double f[6], double out[6])
{
    /* [omega; v] x* [f; n] in linear-first order: [omega x f; omega x n + v x f] */
    double a[3], b[3];
    ah_v3_cross(v + 3, f, out);
    ah_v3_cross(v + 3, f + 3, a);
    ah_v3_cross(v, f, b);
    ah_v3_add(a, b, out + 3);
}

int ah_xi_dot_from_nu(const double xi[9], const double nu[8], double xi_dot[9])
{
    double x[12];
    int i;
    if (!xi || !nu || !xi_dot) return AH_ERR_ARG;
    if (!ah_all_finite(xi, 9) || !ah_all_finite(nu, 8)) return AH_ERR_NONFINITE;
    ah_quat_xi(xi + 3, x);
    for (i = 0; i < 3; ++i) xi_dot[i] = nu[i];
    /* eq 3.15: q_dot = 1/2 Xi(q) omega_B */
    for (i = 0; i < 4; ++i) xi_dot[3 + i] = 0.5 * (x[3 * i] * nu[3] + x[3 * i + 1] * nu[4] + x[3 * i + 2] * nu[5]);
    xi_dot[7] = nu[6];
    xi_dot[8] = nu[7];
    return AH_OK;
}

int ah_nu_dot_from_xi_ddot(const double xi[9], const double xi_dot[9], const double xi_ddot[9], double nu_dot[8])
{
    double x[12], q2, qqd, w[3];
    int i;
    if (!xi || !xi_dot || !xi_ddot || !nu_dot) return AH_ERR_ARG;
    if (!ah_all_finite(xi, 9) || !ah_all_finite(xi_dot, 9) || !ah_all_finite(xi_ddot, 9)) return AH_ERR_NONFINITE;
    q2 = xi[3] * xi[3] + xi[4] * xi[4] + xi[5] * xi[5] + xi[6] * xi[6];
    if (!(q2 > 1e-12)) return AH_ERR_SINGULAR;
    ah_quat_xi(xi + 3, x);
    qqd = xi[3] * xi_dot[3] + xi[4] * xi_dot[4] + xi[5] * xi_dot[5] + xi[6] * xi_dot[6];
    /* omega = 2 Xi^T q_dot / |q|^2; omega_dot = 2 (Xi^T q_ddot - (q.q_dot) omega) / |q|^2 */
    for (i = 0; i < 3; ++i) {
        w[i] = 2.0 * (x[i] * xi_dot[3] + x[3 + i] * xi_dot[4] + x[6 + i] * xi_dot[5] + x[9 + i] * xi_dot[6]) / q2;
    }
    for (i = 0; i < 3; ++i) {
        double xq = x[i] * xi_ddot[3] + x[3 + i] * xi_ddot[4] + x[6 + i] * xi_ddot[5] + x[9 + i] * xi_ddot[6];
        nu_dot[3 + i] = 2.0 * (xq - qqd * w[i]) / q2;
    }
    for (i = 0; i < 3; ++i) nu_dot[i] = xi_ddot[i];
    nu_dot[6] = xi_ddot[7];
    nu_dot[7] = xi_ddot[8];
    return AH_OK;
}

int ah_dyn_store8(const double out[8], double dst[8])
{
    int i;
    if (!ah_all_finite(out, 8)) return AH_ERR_NONFINITE;
    for (i = 0; i < 8; ++i) dst[i] = out[i];
    return AH_OK;
}

int ah_dyn3_from_vehicle(ah_dyn3_md_fn fn, const ah_vehicle_t *p, const double xi[9], const double a[8],
                         const double b[8], double out[8])
{
    ah_dyn_model_t m;
    int st = ah_dyn_model_from_vehicle(p, &m);
    if (st != AH_OK) return st;
    return fn(&m, xi, a, b, out);
}
