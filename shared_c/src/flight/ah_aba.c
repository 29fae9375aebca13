/* ah_aba.c — Featherstone's articulated-body algorithm for the floating base and
 * the two revolute joints (Rigid Body Dynamics Algorithms, 2008: ch. 7, Table 7.1,
 * with the floating base of ch. 9), the recursive model the thesis attempted in
 * section 3.4. The kernel, specialised to this topology, is ah_lane_aba
 * (ah_dyn_kernels.h); ah_aba_batch (ah_dyn_batch.c) runs the same kernel over N states.
 *
 * Gravity is handled by the uniform-field trick: with a_g,i = [R_i^T g_W; 0] the
 * spatial gravity acceleration seen in body i, a'_i = a_i - a_g,i obeys the same
 * recursion without gravity (X a_g,parent = a_g,child since the field is uniform),
 * and a_0 = a'_0 + a_g,0 at the end. Conversions at the entry (nu: v_W -> v_B) and
 * the exit (spatial a_0 -> classical a_W) keep the frame bookkeeping in one place. */
#include "ah_spatial.h"

#include "ah_dyn_kernels.h"
#include "aerohook/ah_math.h"

int ah_aba_md(const ah_dyn_model_t *m, const double xi[9], const double nu[8], const double u_B[8], double nu_dot[8])
{
    double R[9], Rj[18], out[8];
    int st;
    if (!m || !xi || !nu || !u_B || !nu_dot) return AH_ERR_ARG;
    if (!ah_all_finite(nu, 8) || !ah_all_finite(u_B, 8)) return AH_ERR_NONFINITE;
    st = ah_dyn_pose(m, xi, R, Rj);
    if (st != AH_OK) return st;
    if (!(ah_lane_aba(m, R, Rj, nu, u_B, out) > 0.0)) return AH_ERR_NOT_PD; /* also catches NaN */
    return ah_dyn_store8(out, nu_dot);
}

int ah_aba(const ah_vehicle_t *p, const double xi[9], const double nu[8], const double u_B[8], double nu_dot[8])
{
    return ah_dyn3_from_vehicle(ah_aba_md, p, xi, nu, u_B, nu_dot);
}
