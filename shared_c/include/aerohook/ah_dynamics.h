/* ah_dynamics.h — recursive rigid-body dynamics of the UAM: floating base + two
 * revolute joints (what thesis section 3.4 attempted), in the nu / u_B convention of docs/conventions.md.
 *
 *   ah_aba          Featherstone's articulated-body algorithm (forward dynamics)
 *   ah_rnea         recursive Newton-Euler (inverse dynamics)
 *   ah_mass_matrix  joint-space mass matrix (composite-rigid-body algorithm)
 *
 * Conventions (docs/conventions.md):
 *   xi     = [r_W (3), q = [w,x,y,z] body->world (4), theta (2)]
 *   nu     = [v_W (3, world velocity of the {B} origin = base CoM), omega_B (3), theta_dot (2)]
 *   u_B    = [f_t (3, {B}, at the base CoM), tau_t (3, {B}), tau_J (2)]
 *   nu_dot = [a_W (3, world acceleration of the base CoM), omega_dot_B (3), theta_ddot (2)]
 * Gravity g_W = [0, 0, -gravity] acts on every body inside these functions; rotors,
 * drag and friction enter only through u_B. The quaternion of xi need not be exactly
 * unit: it is normalized internally (a zero quaternion gives AH_ERR_SINGULAR).
 *
 * The three ah_vehicle_t entry points are thin: they build an ah_dyn_model_t (a few
 * trig calls) and call the *_md variant. Callers in a loop (the plant, the Python
 * wrapper) build the model once with ah_dyn_model_from_vehicle and call *_md.
 * Every function returns AH_OK or a negative ah_status_t; on failure (NaN/Inf input
 * -> AH_ERR_NONFINITE) the outputs are left untouched. */
#ifndef AH_DYNAMICS_H
#define AH_DYNAMICS_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_params.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AH_NQ 9  /* size of xi */
#define AH_NV 8  /* size of nu, nu_dot, u_B */

/* Precomputed, configuration-independent model (cf. Pinocchio's Model). Body k's
 * frame is {B} (k = 0), {L1}, {L2}; joint k (1, 2) turns about z of {Lk}, whose
 * placement in its parent is  fixed part (R_fix, p_fix) * Rot_z(theta_k)  since
 * modified DH gives T = Rot_x(alpha) Trans_x(a) Trans_z(d) Rot_z(theta + offset). */
typedef struct {
    double gravity;               /* |g| [m/s^2] */
    double mass[AH_NUM_BODIES];   /* [kg] */
    double mcom[AH_NUM_BODIES * 3];     /* m * c, first moment about the frame origin [kg m] */
    double inertia_o[AH_NUM_BODIES * 9];/* rotational inertia about the frame origin, own frame */
    double joint_R[AH_NUM_JOINTS * 9];  /* R_fix of joint k+1 in its parent frame (incl. theta_offset) */
    double joint_p[AH_NUM_JOINTS * 3];  /* p_fix: origin of {L(k+1)} in its parent frame [m] */
    double hook_R[9];             /* hook frame in {L2} (DH row 3) */
    double hook_p[3];
} ah_dyn_model_t;

/* Fill the model from the vehicle parameters. AH_ERR_NONFINITE / AH_ERR_RANGE for
 * non-finite or unphysical masses; m is untouched on failure. */
int ah_dyn_model_from_vehicle(const ah_vehicle_t *p, ah_dyn_model_t *m);

/* Forward dynamics: nu_dot from the state and the body inputs. */
int ah_aba(const ah_vehicle_t *p, const double xi[9], const double nu[8], const double u_B[8], double nu_dot[8]);
/* Inverse dynamics: the body inputs u_B that produce nu_dot. */
int ah_rnea(const ah_vehicle_t *p, const double xi[9], const double nu[8], const double nu_dot[8], double u_B[8]);
/* Mass matrix in nu coordinates, 8x8 row-major: kinetic energy = 1/2 nu^T M nu. */
int ah_mass_matrix(const ah_vehicle_t *p, const double xi[9], double M[64]);

/* The same on a precomputed model. */
int ah_aba_md(const ah_dyn_model_t *m, const double xi[9], const double nu[8], const double u_B[8], double nu_dot[8]);
int ah_rnea_md(const ah_dyn_model_t *m, const double xi[9], const double nu[8], const double nu_dot[8], double u_B[8]);
int ah_mass_matrix_md(const ah_dyn_model_t *m, const double xi[9], double M[64]);

/* xi_dot = [v_W, 1/2 Xi(q) omega_B (eq 3.15), theta_dot] for the given nu. */
int ah_xi_dot_from_nu(const double xi[9], const double nu[8], double xi_dot[9]);
/* nu_dot from the first and second derivatives of xi: a_W = r_ddot, theta_ddot, and
 * omega_dot_B = 2 (Xi(q)^T q_ddot - (q . q_dot) omega_B) / |q|^2 with
 * omega_B = 2 Xi(q)^T q_dot / |q|^2 (the derivative of eq 3.15 solved for omega;
 * the term vec(q_dot* (x) q_dot) vanishes). On |q| = 1 this is 2 Xi(q)^T q_ddot. */
int ah_nu_dot_from_xi_ddot(const double xi[9], const double xi_dot[9], const double xi_ddot[9], double nu_dot[8]);

#ifdef __cplusplus
}
#endif
#endif /* AH_DYNAMICS_H */
