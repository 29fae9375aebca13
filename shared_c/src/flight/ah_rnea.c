/* ah_rnea.c — recursive Newton-Euler inverse dynamics for the floating base and
 * the two revolute joints (Featherstone, Rigid Body Dynamics Algorithms, 2008,
 * ch. 5, Table 5.1, with a moving base): given nu_dot, the base wrench [f_t; tau_t]
 * and the joint torques that produce it. The kernel is ah_lane_rnea
 * (ah_dyn_kernels.h), shared with ah_rnea_batch. Gravity by the uniform-field trick
 * of ah_aba.c: a'_i = a_i - a_g,i. */
#include "ah_spatial.h"

#include "ah_dyn_kernels.h"
#include "aerohook/ah_math.h"

int ah_rnea_md(const ah_dyn_model_t *m, const double xi[9], const double nu[8], const double nu_dot[8], double u_B[8])
{
    double R[9], Rj[18], out[8];
    int st;
    if (!m || !xi || !nu || !nu_dot || !u_B) return AH_ERR_ARG;
    if (!ah_all_finite(nu, 8) || !ah_all_finite(nu_dot, 8)) return AH_ERR_NONFINITE;
    st = ah_dyn_pose(m, xi, R, Rj);
    if (st != AH_OK) return st;
    ah_lane_rnea(m, R, Rj, nu, nu_dot, out);
    return ah_dyn_store8(out, u_B);
}

int ah_rnea(const ah_vehicle_t *p, const double xi[9], const double nu[8], const double nu_dot[8], double u_B[8])
{
    return ah_dyn3_from_vehicle(ah_rnea_md, p, xi, nu, nu_dot, u_B);
}
