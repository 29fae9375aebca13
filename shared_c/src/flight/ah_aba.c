/* ah_aba.c — Featherstone's articulated-body algorithm for the floating base and
 * the two revolute joints (Rigid Body Dynamics Algorithms, 2008: ch. 7, with the
 * floating base of ch. 9), the recursive model the thesis attempted in section 3.4.
 *
 * Gravity is handled by the uniform-field trick: with a_g,i = [R_i^T g_W; 0] the
 * spatial gravity acceleration seen in body i, a'_i = a_i - a_g,i obeys the same
 * recursion without gravity (X a_g,parent = a_g,child since the field is uniform),
 * and a_0 = a'_0 + a_g,0 at the end. Conversions at the entry (nu: v_W -> v_B) and
 * the exit (spatial a_0 -> classical a_W) keep the frame bookkeeping in one place. */
#include "ah_spatial.h"

#include <math.h>

#include "aerohook/ah_math.h"

/* x = A^-1 b for the symmetric positive definite 6x6 A (destroyed): Cholesky
 * in place, fixed size so the compiler unrolls it (ah_chol is general-n). */
static int solve6_spd(double A[36], const double b[6], double x[6])
{
    double y[6];
    int i, j, k;
    double inv[6];
    for (j = 0; j < 6; ++j) {
        double d = A[6 * j + j];
        for (k = 0; k < j; ++k) d -= A[6 * j + k] * A[6 * j + k];
        if (!(d > 0.0)) return AH_ERR_NOT_PD; /* also catches NaN */
        inv[j] = 1.0 / sqrt(d);
        for (i = j + 1; i < 6; ++i) {
            double s = A[6 * i + j];
            for (k = 0; k < j; ++k) s -= A[6 * i + k] * A[6 * j + k];
            A[6 * i + j] = s * inv[j];
        }
    }
    for (i = 0; i < 6; ++i) {
        double s = b[i];
        for (k = 0; k < i; ++k) s -= A[6 * i + k] * y[k];
        y[i] = s * inv[i];
    }
    for (i = 5; i >= 0; --i) {
        double s = y[i];
        for (k = i + 1; k < 6; ++k) s -= A[6 * k + i] * x[k];
        x[i] = s * inv[i];
    }
    return AH_OK;
}

int ah_aba_md(const ah_dyn_model_t *m, const double xi[9], const double nu[8], const double u_B[8], double nu_dot[8])
{
    ah_dyn_pose_t ps;
    double v[AH_NUM_BODIES][6], c[AH_NUM_BODIES][6], pA[AH_NUM_BODIES][6], IA[AH_NUM_BODIES][36];
    double U[AH_NUM_BODIES][6], D[AH_NUM_BODIES], uu[AH_NUM_BODIES], a[AH_NUM_BODIES][6];
    double Iv[6], gW[3], gB[3], rhs[6], qdd[AH_NUM_JOINTS], out[8];
    int i, j, k, st;

    if (!m || !xi || !nu || !u_B || !nu_dot) return AH_ERR_ARG;
    if (!ah_all_finite(nu, 8) || !ah_all_finite(u_B, 8)) return AH_ERR_NONFINITE;
    st = ah_dyn_pose(m, xi, &ps);
    if (st != AH_OK) return st;

    /* pass 1 (outward): velocities, velocity-product accelerations, bias forces */
    ah_m3_tmulv(ps.R, nu, v[0]); /* v_B = R^T v_W */
    for (i = 0; i < 3; ++i) v[0][3 + i] = nu[3 + i];
    for (k = 1; k < AH_NUM_BODIES; ++k) {
        double qd = nu[5 + k];
        ah_dyn_motion_to_child(ps.Rj + 9 * (k - 1), ps.pj + 3 * (k - 1), v[k - 1], v[k]);
        v[k][5] += qd;
        /* c = v x (S qd) with S = e_6: [v_lin x z qd; omega x z qd] */
        c[k][0] = v[k][1] * qd;  c[k][1] = -v[k][0] * qd; c[k][2] = 0.0;
        c[k][3] = v[k][4] * qd;  c[k][4] = -v[k][3] * qd; c[k][5] = 0.0;
    }
    for (k = 0; k < AH_NUM_BODIES; ++k) {
        ah_dyn_body_inertia6(m, k, IA[k]);
        ah_dyn_body_apply(m, k, v[k], Iv);
        ah_dyn_cross_force(v[k], Iv, pA[k]);
    }
    /* the rotor wrench acts on the base at the {B} origin */
    for (i = 0; i < 6; ++i) pA[0][i] -= u_B[i];

    /* pass 2 (inward): articulated inertias and bias forces */
    for (k = AH_NUM_BODIES - 1; k >= 1; --k) {
        double Ia[36], pa[6];
        for (i = 0; i < 6; ++i) U[k][i] = IA[k][6 * i + 5];
        D[k] = U[k][5];
        if (!(D[k] > 0.0)) return AH_ERR_NOT_PD;
        uu[k] = u_B[5 + k] - pA[k][5];
        {
            double UoD[6], inv_d = 1.0 / D[k];
            for (i = 0; i < 6; ++i) UoD[i] = U[k][i] * inv_d;
            /* I^a = I^A - U U^T / D, symmetric: one triangle, mirrored */
            for (i = 0; i < 6; ++i)
                for (j = i; j < 6; ++j) Ia[6 * i + j] = Ia[6 * j + i] = IA[k][6 * i + j] - UoD[i] * U[k][j];
            for (i = 0; i < 6; ++i) {
                double s = pA[k][i] + UoD[i] * uu[k];
                for (j = 0; j < 6; ++j) s += Ia[6 * i + j] * c[k][j];
                pa[i] = s;
            }
        }
        ah_dyn_inertia_to_parent_add(ps.Rj + 9 * (k - 1), ps.pj + 3 * (k - 1), Ia, IA[k - 1]);
        ah_dyn_force_to_parent_add(ps.Rj + 9 * (k - 1), ps.pj + 3 * (k - 1), pa, pA[k - 1]);
    }

    /* base: I^A_0 a'_0 = -p^A_0 */
    for (i = 0; i < 6; ++i) rhs[i] = -pA[0][i];
    st = solve6_spd(IA[0], rhs, a[0]);
    if (st != AH_OK) return st;

    /* pass 3 (outward): joint accelerations */
    for (k = 1; k < AH_NUM_BODIES; ++k) {
        double s = uu[k];
        ah_dyn_motion_to_child(ps.Rj + 9 * (k - 1), ps.pj + 3 * (k - 1), a[k - 1], a[k]);
        for (i = 0; i < 6; ++i) {
            a[k][i] += c[k][i];
            s -= U[k][i] * a[k][i];
        }
        qdd[k - 1] = s / D[k];
        a[k][5] += qdd[k - 1];
    }

    /* exit: add gravity back, spatial -> classical acceleration of the base origin:
     * a_W = R (v_B_dot + omega x v_B) */
    ah_v3_set(gW, 0.0, 0.0, -m->gravity);
    ah_m3_tmulv(ps.R, gW, gB);
    {
        double lin[3], wxv[3];
        ah_v3_cross(v[0] + 3, v[0], wxv);
        for (i = 0; i < 3; ++i) lin[i] = a[0][i] + gB[i] + wxv[i];
        ah_m3_mulv(ps.R, lin, out);
    }
    for (i = 0; i < 3; ++i) out[3 + i] = a[0][3 + i];
    out[6] = qdd[0];
    out[7] = qdd[1];
    return ah_dyn_store8(out, nu_dot);
}

int ah_aba(const ah_vehicle_t *p, const double xi[9], const double nu[8], const double u_B[8], double nu_dot[8])
{
    return ah_dyn3_from_vehicle(ah_aba_md, p, xi, nu, u_B, nu_dot);
}
