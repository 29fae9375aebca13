/* ah_crba.c — the composite-rigid-body algorithm (Featherstone, Rigid Body
 * Dynamics Algorithms, 2008, ch. 6, Table 6.2) for the joint-space mass matrix,
 * mapped to nu coordinates. The kernel is ah_lane_crba (ah_dyn_kernels.h), shared
 * with ah_mass_matrix_batch.
 *
 * CRBA gives M_s for s = [v_B; omega_B; theta_dot] (v_B = R^T v_W, body frame).
 * With s = T nu, T = blockdiag(R^T, 1_5), the kinetic energy 1/2 s^T M_s s equals
 * 1/2 nu^T (T^T M_s T) nu, so M = T^T M_s T. M maps nu_dot to the generalized force
 * conjugate to nu, [R f_t; tau_t; tau_J] (plus velocity and gravity terms).
 * Composite inertias of rigid bodies are rigid, so they are kept as (m, h, I_o)
 * rather than 6x6 matrices. */
#include "ah_spatial.h"

#include "ah_dyn_kernels.h"
#include "aerohook/ah_math.h"

int ah_mass_matrix_md(const ah_dyn_model_t *m, const double xi[9], double M[64])
{
    double R[9], Rj[18], out[64];
    int i, st;
    if (!m || !xi || !M) return AH_ERR_ARG;
    st = ah_dyn_pose(m, xi, R, Rj);
    if (st != AH_OK) return st;
    ah_lane_crba(m, R, Rj, out);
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
