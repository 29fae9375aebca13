/* ah_rotation.h — unit quaternions, rotation vectors, generalized Rodrigues
 * parameters and Denavit-Hartenberg transforms.
 *
 * Conventions (docs/conventions.md): q = [w, x, y, z], Hamilton product (eq 3.9a),
 * q maps body to world (v_W = R(q) v_B), angular velocity omega in the body frame,
 * q_{k+1} = q_k (x) dq(omega dt). Homogeneous transforms are row-major double[16]. */
#ifndef AH_ROTATION_H
#define AH_ROTATION_H

#include "aerohook/ah_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* out = p (x) q, Hamilton product, eq 3.9a. out may alias p or q. */
void ah_quat_mul(const double p[4], const double q[4], double out[4]);
/* out = q*, eq 3.11 (the inverse of a unit quaternion) */
void ah_quat_conj(const double q[4], double out[4]);
/* Scales q to unit norm. AH_ERR_SINGULAR for a (near) zero quaternion,
 * AH_ERR_NONFINITE for NaN/Inf; q is left unchanged on failure. */
int ah_quat_normalize(double q[4]);
/* out = R(q) v by Rodrigues' formula, eq 3.14. out may alias v. */
void ah_quat_rotate(const double q[4], const double v[3], double out[3]);
/* out = R(q)^T v (world to body). out may alias v. */
void ah_quat_rotate_inv(const double q[4], const double v[3], double out[3]);
/* R(q), eq 3.12 with the sign of the skew term corrected (docs/conventions.md). */
void ah_quat_to_mat(const double q[4], double r[9]);
/* Quaternion of a rotation matrix (Shepperd's method, w >= 0). */
void ah_quat_from_mat(const double r[9], double q[4]);
/* Xi(q), the 4x3 matrix of eq 3.15: q_dot = 1/2 Xi(q) omega. */
void ah_quat_xi(const double q[4], double xi[12]);
/* Omega(omega), the 4x4 matrix of eq 3.16b: q_{k+1} = Omega q_k. Well defined
 * as |omega| -> 0 (psi uses sin(x)/x with its series near zero). */
void ah_quat_omega(const double omega[3], double dt, double om[16]);
/* out = q (x) dq with dq the rotation by omega*dt (eq 3.16), renormalized. */
void ah_quat_propagate(const double q[4], const double omega[3], double dt, double out[4]);
/* Rotation vector -> quaternion, eq 5.5; stable at |rv| -> 0. */
void ah_quat_from_rotvec(const double rv[3], double q[4]);
/* Quaternion -> rotation vector with angle in [0, pi] (q and -q give the same
 * answer); stable near 0 and near pi. */
void ah_quat_to_rotvec(const double q[4], double rv[3]);
/* Error quaternion -> generalized Rodrigues parameters, eq 5.21:
 * dtheta = f / (a + dq_w) * dq_xyz. AH_ERR_SINGULAR when a + dq_w == 0. */
int ah_grp_from_quat(const double dq[4], double a, double f, double dtheta[3]);
/* Generalized Rodrigues parameters -> error quaternion, eq 5.22a-b. */
int ah_quat_from_grp(const double dtheta[3], double a, double f, double dq[4]);

/* One row of the modified (Craig) DH table (docs/conventions.md). */
typedef struct {
    double alpha;        /* alpha_{i-1} [rad] */
    double a;            /* a_{i-1} [m] */
    double d;            /* d_i [m] */
    double theta_offset; /* added to the joint angle [rad] */
} ah_dh_row_t;

/* ^{i-1}T_i of eq 3.31 for joint angle theta (theta_offset added). */
void ah_dh_transform(const ah_dh_row_t *row, double theta, double t[16]);
/* Chain product of eq 3.32: t_out[16*i .. 16*i+15] = ^0 T_{i+1} for i < n.
 * theta[i] is the joint angle of row i (pass 0 for fixed rows). n in 1..8. */
int ah_dh_chain(const ah_dh_row_t *rows, const double *theta, int n, double *t_out);
/* c = a b for 4x4 homogeneous transforms (c may not alias). */
void ah_tf_mul(const double a[16], const double b[16], double c[16]);

#ifdef __cplusplus
}
#endif
#endif /* AH_ROTATION_H */
