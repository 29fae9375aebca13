/* ah_dyn_model.c — the precomputed dynamics model, the single calls' poses and the
 * nu <-> xi_dot conversions. */
#include "ah_spatial.h"

#include "ah_dyn_lane.h"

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

int ah_dyn_pose(const ah_dyn_model_t *m, const double xi[9], double R[9], double Rj[18])
{
    double c[AH_NUM_JOINTS], s[AH_NUM_JOINTS], n2;
    int k;
    if (!ah_all_finite(xi, 9)) return AH_ERR_NONFINITE;
    n2 = xi[3] * xi[3] + xi[4] * xi[4] + xi[5] * xi[5] + xi[6] * xi[6];
    if (!isfinite(n2)) return AH_ERR_NONFINITE;
    if (n2 < AH_LANE_Q2_MIN) return AH_ERR_SINGULAR;
    for (k = 0; k < AH_NUM_JOINTS; ++k) {
        double th = xi[7 + k];
        if (fabs(th) <= AH_LANE_TRIG_MAX) {
            ah_lane_sincos(th, &c[k], &s[k]); /* what the batch kernels use: batch rows equal single calls */
        } else {
            c[k] = cos(th);
            s[k] = sin(th);
        }
    }
    (void)ah_lane_pose(m, xi, c, s, R, Rj);
    return AH_OK;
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
