/* ah_kinematics.c — forward kinematics (eqs 3.31-3.32, 3.40-3.41) and the body and
 * system Jacobians (eqs 3.33-3.38, 3.48-3.50) of the UAM. */
#include "aerohook/ah_kinematics.h"

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

/* x in the parent frame of the row-major 4x4 homogeneous transform t */
static void tf_apply(const double t[16], const double x[3], double out[3])
{
    int i;
    for (i = 0; i < 3; ++i) out[i] = t[4 * i] * x[0] + t[4 * i + 1] * x[1] + t[4 * i + 2] * x[2] + t[4 * i + 3];
}

/* ^L0 J_t column of joint j for point x: Z_j x (x - r_Jj) (eq 3.36c, sign of 3.36b) */
static void jt_column(const double z[3], const double rj[3], const double x[3], double col[3])
{
    double d[3];
    ah_v3_sub(x, rj, d);
    ah_v3_cross(z, d, col);
}

int ah_kinematics(const ah_vehicle_t *p, const double xi[9], ah_kin_t *k)
{
    ah_kin_t out;
    double q[4], tw[16], chain[3 * 16], th[3], rj[AH_NUM_JOINTS * 3];
    int i, f, b, j, st;
    if (!p || !xi || !k) return AH_ERR_ARG;
    if (!ah_all_finite(xi, 9)) return AH_ERR_NONFINITE;
    for (i = 0; i < 4; ++i) q[i] = xi[3 + i];
    st = ah_quat_normalize(q);
    if (st != AH_OK) return st;

    /* ^W T_L0 (eq 3.18) */
    {
        double r[9];
        ah_quat_to_mat(q, r);
        for (i = 0; i < 16; ++i) tw[i] = 0.0;
        for (i = 0; i < 3; ++i) {
            for (j = 0; j < 3; ++j) tw[4 * i + j] = r[3 * i + j];
            tw[4 * i + 3] = xi[i];
        }
        tw[15] = 1.0;
    }
    /* ^L0 T_Li, eq 3.32; the hook row has no joint angle */
    th[0] = xi[7];
    th[1] = xi[8];
    th[2] = 0.0;
    st = ah_dh_chain(p->dh, th, 3, chain);
    if (st != AH_OK) return st;
    if (!ah_all_finite(chain, 3 * 16)) return AH_ERR_NONFINITE;
    for (i = 0; i < 16; ++i) out.T_L0[i] = (i % 5 == 0) ? 1.0 : 0.0;
    for (i = 0; i < 3 * 16; ++i) out.T_L0[16 + i] = chain[i];
    for (f = 0; f < AH_KIN_NFRAMES; ++f) ah_tf_mul(tw, out.T_L0 + 16 * f, out.T_W + 16 * f);

    for (b = 0; b < AH_NUM_BODIES; ++b) {
        tf_apply(out.T_L0 + 16 * b, p->bodies[b].com, out.com_L0 + 3 * b);
        tf_apply(out.T_W + 16 * b, p->bodies[b].com, out.com_W + 3 * b);
    }
    for (i = 0; i < 3; ++i) {
        out.hook_L0[i] = out.T_L0[16 * 3 + 4 * i + 3];
        out.hook_W[i] = out.T_W[16 * 3 + 4 * i + 3];
    }
    /* joint j turns about z of {Lj}, whose origin lies on the axis (eq 3.34) */
    for (j = 0; j < AH_NUM_JOINTS; ++j) {
        const double *t = out.T_L0 + 16 * (j + 1);
        for (i = 0; i < 3; ++i) {
            out.axis_L0[3 * j + i] = t[4 * i + 2];
            rj[3 * j + i] = t[4 * i + 3];
        }
    }
    /* eqs 3.33-3.38: body i moves with the joints j <= i; the base (i = 0) not at all */
    for (b = 0; b < AH_NUM_BODIES; ++b) {
        for (j = 0; j < AH_NUM_JOINTS; ++j) {
            double ct[3] = {0.0, 0.0, 0.0}, cw[3] = {0.0, 0.0, 0.0};
            if (j + 1 <= b) {
                jt_column(out.axis_L0 + 3 * j, rj + 3 * j, out.com_L0 + 3 * b, ct);
                ah_v3_copy(out.axis_L0 + 3 * j, cw);
            }
            for (i = 0; i < 3; ++i) {
                out.Jt_L0[6 * b + 2 * i + j] = ct[i];
                out.Jw_L0[6 * b + 2 * i + j] = cw[i];
            }
        }
    }
    for (j = 0; j < AH_NUM_JOINTS; ++j) {
        double ct[3];
        jt_column(out.axis_L0 + 3 * j, rj + 3 * j, out.hook_L0, ct);
        for (i = 0; i < 3; ++i) out.Jt_hook_L0[2 * i + j] = ct[i];
    }
    /* non-finite body CoMs (or an overflowing r_W) show up in the world positions;
     * everything else derives from the chain checked above */
    if (!ah_all_finite(out.com_W, 3 * AH_NUM_BODIES) || !ah_all_finite(out.hook_W, 3)) return AH_ERR_NONFINITE;
    *k = out;
    return AH_OK;
}

/* Rows of J nu for a point x (in {L0}) with fixed-base Jacobians jt, jw (3x2):
 * v_W = v + R (omega_B x x + jt theta_dot) = v - R [x]x omega_B + R jt theta_dot,
 * omega_W = R omega_B + R jw theta_dot. Writes 3 rows of each into jv, jo (x 8). */
static void point_rows_nu(const double r[9], const double x[3], const double jt[6], const double jw[6],
                          double *jv, double *jo)
{
    double sx[9], rsx[9];
    int i, j;
    ah_m3_skew(x, sx);
    ah_m3_mul(r, sx, rsx);
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            jv[8 * i + j] = (i == j) ? 1.0 : 0.0;
            jv[8 * i + 3 + j] = -rsx[3 * i + j];
            jo[8 * i + j] = 0.0;
            jo[8 * i + 3 + j] = r[3 * i + j];
        }
        for (j = 0; j < 2; ++j) {
            jv[8 * i + 6 + j] = r[3 * i] * jt[j] + r[3 * i + 1] * jt[2 + j] + r[3 * i + 2] * jt[4 + j];
            jo[8 * i + 6 + j] = r[3 * i] * jw[j] + r[3 * i + 1] * jw[2 + j] + r[3 * i + 2] * jw[4 + j];
        }
    }
}

/* what every Jacobian below starts from: its output J given, the kinematics at xi, the
 * unit attitude quaternion q and its rotation matrix r (J is written only after this) */
static int kin_rot(const ah_vehicle_t *p, const double xi[9], const double *J, ah_kin_t *k, double q[4],
                   double r[9])
{
    int i, st;
    if (!J) return AH_ERR_ARG;
    st = ah_kinematics(p, xi, k);
    if (st != AH_OK) return st;
    for (i = 0; i < 4; ++i) q[i] = xi[3 + i];
    st = ah_quat_normalize(q);
    if (st != AH_OK) return st;
    ah_quat_to_mat(q, r);
    return AH_OK;
}

int ah_system_jacobian_nu(const ah_vehicle_t *p, const double xi[9], double J[144])
{
    ah_kin_t k;
    double q[4], r[9];
    int b, st = kin_rot(p, xi, J, &k, q, r);
    if (st != AH_OK) return st;
    for (b = 0; b < AH_NUM_BODIES; ++b)
        point_rows_nu(r, k.com_L0 + 3 * b, k.Jt_L0 + 6 * b, k.Jw_L0 + 6 * b, J + 24 * b, J + 72 + 24 * b);
    return AH_OK;
}

int ah_hook_jacobian_nu(const ah_vehicle_t *p, const double xi[9], double J[48])
{
    ah_kin_t k;
    double q[4], r[9];
    int st = kin_rot(p, xi, J, &k, q, r);
    if (st != AH_OK) return st;
    /* the hook frame is fixed on link 2: link 2's angular Jacobian */
    point_rows_nu(r, k.hook_L0, k.Jt_hook_L0, k.Jw_L0 + 6 * 2, J, J + 24);
    return AH_OK;
}

int ah_system_jacobian_xi(const ah_vehicle_t *p, const double xi[9], double J[189])
{
    ah_kin_t k;
    double r[9], q[4], x4[12], out[189];
    int b, i, j, st;
    st = kin_rot(p, xi, J, &k, q, r);
    if (st != AH_OK) return st;
    ah_quat_xi(q, x4);
    for (i = 0; i < 189; ++i) out[i] = 0.0;
    for (b = 0; b < AH_NUM_BODIES; ++b) {
        /* eq 3.49: [1 | -2 R [r_Bi]x Xi(q)^T | R J_t,i] */
        double sx[9], rsx[9];
        double *rows = out + 27 * b;
        ah_m3_skew(k.com_L0 + 3 * b, sx);
        ah_m3_mul(r, sx, rsx);
        for (i = 0; i < 3; ++i) {
            rows[9 * i + i] = 1.0;
            for (j = 0; j < 4; ++j) {
                /* (rsx Xi^T)_ij = sum_l rsx_il Xi_jl */
                rows[9 * i + 3 + j] = -2.0 * (rsx[3 * i] * x4[3 * j] + rsx[3 * i + 1] * x4[3 * j + 1] +
                                              rsx[3 * i + 2] * x4[3 * j + 2]);
            }
            for (j = 0; j < 2; ++j)
                rows[9 * i + 7 + j] = r[3 * i] * k.Jt_L0[6 * b + j] + r[3 * i + 1] * k.Jt_L0[6 * b + 2 + j] +
                                      r[3 * i + 2] * k.Jt_L0[6 * b + 4 + j];
        }
    }
    for (b = 0; b < AH_NUM_BODIES; ++b) {
        /* eq 3.50: [0 | 2 [q*]_R | [0; R J_w,i]], [q*]_R = [[w, v^T], [-v, w 1 + [v]x]] */
        double *rows = out + 81 + 36 * b;
        double w = q[0], v[3], vx[9];
        v[0] = q[1]; v[1] = q[2]; v[2] = q[3];
        ah_m3_skew(v, vx);
        rows[3] = 2.0 * w;
        for (j = 0; j < 3; ++j) rows[4 + j] = 2.0 * v[j];
        for (i = 0; i < 3; ++i) {
            rows[9 * (i + 1) + 3] = -2.0 * v[i];
            for (j = 0; j < 3; ++j) rows[9 * (i + 1) + 4 + j] = 2.0 * ((i == j ? w : 0.0) + vx[3 * i + j]);
            for (j = 0; j < 2; ++j)
                rows[9 * (i + 1) + 7 + j] = r[3 * i] * k.Jw_L0[6 * b + j] + r[3 * i + 1] * k.Jw_L0[6 * b + 2 + j] +
                                            r[3 * i + 2] * k.Jw_L0[6 * b + 4 + j];
        }
    }
    for (i = 0; i < 189; ++i) J[i] = out[i];
    return AH_OK;
}
