/* ah_lagrange.h — the thesis's Euler-Lagrange model of the UAM (section 3.3,
 * eqs 3.40-3.79) in the generalized coordinates xi = [r_W (3), q (4), theta (2)].
 *
 *   M(xi)        = J^T M_L J                                   (eq 3.59, with v of eq 3.55)
 *   C(xi, xi_dot) from the Christoffel symbols of M            (eq 3.60, sign corrected)
 *   g(xi)        = grad E_pot                                  (eq 3.61)
 *   f_xi         = M_F u_B,  M_F = blockdiag(R(q), 2 Xi(q), I2) (eqs 3.62-3.64)
 *   forward:  xi_ddot from P xi_ddot = P M^-1 (f_xi - C xi_dot - g)   (eqs 3.76-3.79)
 *             plus the constraint  J_phi xi_ddot = -J_phi_dot xi_dot  (eq 3.72)
 *   inverse:  u_B from P_u (M xi_ddot + C xi_dot + g) = P_u f_xi     (eq 3.77)
 *
 * The partial derivatives of M that the Christoffel symbols need are exact: M is
 * evaluated in forward-mode dual numbers (one value + up to AH_LG_DUAL_MAX
 * derivative directions), never by finite differences.
 *
 * Where the thesis is wrong, and what this code does instead:
 *   - eq 3.12 prints "- 2 w [v]x" in R(q); the plus sign is used (docs/conventions.md).
 *   - eq 3.60 prints "+ dM_jk/dxi_i"; the Christoffel symbols of the first kind
 *     have a MINUS there. With the plus sign M_dot - 2C is not skew-symmetric and
 *     the model does not conserve energy. The minus sign is used.
 *   - eq 3.36a writes Z x (r_J - r_B); the velocity of B about joint J is
 *     Z x (r_B - r_J), as eq 3.36b-c (and this code) have it.
 *   - typos without consequence here: eq 3.42 starts with r_L0 for r_L0_dot, and
 *     eq 3.70a writes lambda J_phi for J_phi^T lambda.
 *   - eq 3.79 fixes only P xi_ddot (P has rank 8): the component of xi_ddot along
 *     the constraint normal is left open there. It is fixed by eq 3.72,
 *     q . q_ddot = -|q_dot|^2, which ah_lagrange_fd enforces exactly (dropping it
 *     makes |q| drift at second order).
 *   - eq 3.53 leaves g_0 undefined and the thesis writes g = [0 0 g] elsewhere
 *     (eqs 3.82, 5.34d). In the ENU world the potential is E_pot = sum m_i g z_i,
 *     i.e. E_pot = -sum m_i g_W . r_i with g_W = [0, 0, -gravity] (so g_0 = +g e_z
 *     is right in eq 3.53, but it is not the gravity vector). Gravity is part of
 *     g(xi), never of u_B.
 *
 * The quaternion of xi is normalized first (AH_ERR_SINGULAR when |q| ~ 0); every
 * formula, and every derivative of M, is then the thesis's at that unit q. The
 * result is independent of v > 0 only when xi_dot satisfies the Pfaffian
 * constraint q . q_dot = 0 (eq 3.70b). Matrices are row-major. Every function
 * returns AH_OK or a negative ah_status_t and leaves its outputs untouched on
 * failure (NULL -> AH_ERR_ARG, NaN/Inf -> AH_ERR_NONFINITE). Nothing allocates;
 * ah_lagrange_fd needs about 12 KB of stack on the Cortex-M7 (dual-number M). */
#ifndef AH_LAGRANGE_H
#define AH_LAGRANGE_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_params.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AH_LG_NX 9        /* generalized coordinates xi */
#define AH_LG_NU 8        /* body inputs u_B = [f_t, tau_t, tau_J] (eq 3.65) */
#define AH_LG_DUAL_MAX 9  /* derivative directions a dual number can carry */

/* M(xi) of eq 3.59 (9x9). Any finite v (v > 0 gives a positive definite M). */
int ah_lagrange_mass(const ah_vehicle_t *p, double v, const double xi[9], double M[81]);

/* M and its exact partial derivatives dM[81*k + 9*i + j] = dM_ij / dxi_k
 * (k = 0..8; the k < 3 slices are zero: M does not depend on r_W). */
int ah_lagrange_mass_deriv(const ah_vehicle_t *p, double v, const double xi[9], double M[81], double dM[729]);

/* M, C (eq 3.60, Christoffel symbols of M) and g (eq 3.61) in one call. Any of
 * M, C, g may be NULL. xi_dot may be NULL only when C is NULL. */
int ah_lagrange_terms(const ah_vehicle_t *p, double v, const double xi[9], const double xi_dot[9],
                      double M[81], double C[81], double g[9]);

/* Kinetic 1/2 xi_dot^T M xi_dot (eq 3.52) and potential energy (eq 3.53) [J]. */
int ah_lagrange_energy(const ah_vehicle_t *p, double v, const double xi[9], const double xi_dot[9],
                       double *e_kin, double *e_pot);

/* M_F of eq 3.63 (9x8): f_xi = M_F u_B (eq 3.64), for the normalized q of xi. */
int ah_lagrange_force_map(const double xi[9], double MF[72]);

/* Constrained forward dynamics (eqs 3.72, 3.76-3.79): xi_ddot. v > 0. */
int ah_lagrange_fd(const ah_vehicle_t *p, double v, const double xi[9], const double xi_dot[9],
                   const double u_B[8], double xi_ddot[9]);

/* Constrained inverse dynamics (eq 3.77): the u_B with
 * P_u (M xi_ddot + C xi_dot + g - M_F u_B) = 0. The remainder, along the
 * constraint normal J_phi^T, is the constraint force; any finite v. */
int ah_lagrange_id(const ah_vehicle_t *p, double v, const double xi[9], const double xi_dot[9],
                   const double xi_ddot[9], double u_B[8]);

#ifdef __cplusplus
}
#endif
#endif /* AH_LAGRANGE_H */
