/* ah_crba.c — the composite-rigid-body algorithm (Featherstone, Rigid Body
 * Dynamics Algorithms, 2008, ch. 6) for the joint-space mass matrix, mapped to nu
 * coordinates.
 *
 * CRBA gives M_s for s = [v_B; omega_B; theta_dot] (v_B = R^T v_W, body frame).
 * With s = T nu, T = blockdiag(R^T, 1_5), the kinetic energy 1/2 s^T M_s s equals
 * 1/2 nu^T (T^T M_s T) nu, so M = T^T M_s T. M maps nu_dot to the generalized force
 * conjugate to nu, [R f_t; tau_t; tau_J] (plus velocity and gravity terms).
 * Composite inertias of rigid bodies are rigid, so they are kept as (m, h, I_o)
 * rather than 6x6 matrices. */
#include "ah_spatial.h"

#include "aerohook/ah_math.h"

int ah_mass_matrix_md(const ah_dyn_model_t *m, const double xi[9], double M[64])
{
    ah_dyn_pose_t ps;
    double cm[AH_NUM_BODIES], ch[AH_NUM_BODIES][3], cI[AH_NUM_BODIES][9], F[AH_NUM_JOINTS][6], out[64];
    int i, j, k;
    int st;

    if (!m || !xi || !M) return AH_ERR_ARG;
    st = ah_dyn_pose(m, xi, &ps);
    if (st != AH_OK) return st;

    for (k = 0; k < AH_NUM_BODIES; ++k) {
        cm[k] = m->mass[k];
        for (i = 0; i < 3; ++i) ch[k][i] = m->mcom[3 * k + i];
        for (i = 0; i < 9; ++i) cI[k][i] = m->inertia_o[9 * k + i];
    }
    for (k = AH_NUM_BODIES - 1; k >= 1; --k)
        ah_dyn_rigid_to_parent_add(ps.Rj + 9 * (k - 1), ps.pj + 3 * (k - 1), cm[k], ch[k], cI[k], &cm[k - 1],
                                   ch[k - 1], cI[k - 1]);

    for (i = 0; i < 64; ++i) out[i] = 0.0;
    /* joint k's column: F = I^c_k S = [z x h; I_o z] with S = e_6 (z of {Lk}) */
    for (k = 1; k < AH_NUM_BODIES; ++k) {
        double *f = F[k - 1];
        f[0] = -ch[k][1];
        f[1] = ch[k][0];
        f[2] = 0.0;
        for (i = 0; i < 3; ++i) f[3 + i] = cI[k][3 * i + 2];
        out[8 * (5 + k) + 5 + k] = f[5];
    }
    /* carry joint 2's column to {L1} (its theta_1 entry) and both to the base */
    {
        double f1[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        ah_dyn_force_to_parent_add(ps.Rj + 9, ps.pj + 3, F[1], f1);
        out[8 * 6 + 7] = f1[5];
        for (i = 0; i < 6; ++i) F[1][i] = 0.0;
        ah_dyn_force_to_parent_add(ps.Rj, ps.pj, f1, F[1]);
        for (i = 0; i < 6; ++i) f1[i] = 0.0;
        ah_dyn_force_to_parent_add(ps.Rj, ps.pj, F[0], f1);
        for (i = 0; i < 6; ++i) F[0][i] = f1[i];
    }
    /* base block in nu coordinates: [[m 1, -R [h]x], [[h]x R^T, I_o]] and the joint
     * columns with their force part rotated to {W} */
    {
        double hx[9];
        ah_m3_skew(ch[0], hx);
        for (i = 0; i < 3; ++i) {
            out[8 * i + i] = cm[0];
            for (j = 0; j < 3; ++j) {
                out[8 * i + 3 + j] = -(ps.R[3 * i] * hx[j] + ps.R[3 * i + 1] * hx[3 + j] + ps.R[3 * i + 2] * hx[6 + j]);
                out[8 * (3 + i) + 3 + j] = cI[0][3 * i + j];
            }
        }
        for (k = 0; k < AH_NUM_JOINTS; ++k)
            for (i = 0; i < 3; ++i) {
                out[8 * i + 6 + k] = ps.R[3 * i] * F[k][0] + ps.R[3 * i + 1] * F[k][1] + ps.R[3 * i + 2] * F[k][2];
                out[8 * (3 + i) + 6 + k] = F[k][3 + i];
            }
    }
    /* exactly symmetric: mirror the upper triangle */
    for (i = 0; i < 8; ++i)
        for (j = i + 1; j < 8; ++j) out[8 * j + i] = out[8 * i + j];
    if (!ah_all_finite(out, 64)) return AH_ERR_NONFINITE;
    for (i = 0; i < 64; ++i) M[i] = out[i];
    return AH_OK;
}

int ah_mass_matrix(const ah_vehicle_t *p, const double xi[9], double M[64])
{
    ah_dyn_model_t m;
    int st = ah_dyn_model_from_vehicle(p, &m);
    if (st != AH_OK) return st;
    return ah_mass_matrix_md(&m, xi, M);
}
