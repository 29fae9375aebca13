/* ah_kinematics.h — forward kinematics and Jacobians of the UAM (thesis 3.2-3.3).
 *
 * Frames: {W} world (ENU), {L0} = {B} the base (origin at the base CoM), {L1}, {L2}
 * the links by the modified-DH table of docs/conventions.md (rows in ah_vehicle_t.dh),
 * {L3} the hook frame (third DH row, fixed on link 2; its origin is the hook).
 * Body i's CoM is ah_vehicle_t.bodies[i].com in {Li}.
 * The quaternion of xi is normalized before use (a zero one gives AH_ERR_SINGULAR);
 * NaN/Inf inputs give AH_ERR_NONFINITE and leave the outputs untouched.
 *
 * Erratum followed: eq 3.36a prints Z x (r_J - r_B); the velocity of B_i from a
 * rotation about an axis through J_j is Z x (r_B - r_J) (eq 3.36b's r_{B_i}^{J_j}). */
#ifndef AH_KINEMATICS_H
#define AH_KINEMATICS_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_params.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AH_KIN_NFRAMES 4    /* {L0}, {L1}, {L2}, hook */
#define AH_JAC_XI_ROWS 21   /* 3 N_B translational + 4 N_B rotational rows (eq 3.48) */
#define AH_JAC_NU_ROWS 18   /* 3 N_B translational + 3 N_B rotational rows */

typedef struct {
    double T_L0[AH_KIN_NFRAMES * 16]; /* ^L0 T_F, row-major 4x4, F = L0 (identity), L1, L2, hook (eq 3.32) */
    double T_W[AH_KIN_NFRAMES * 16];  /* ^W T_F = ^W T_L0 ^L0 T_F (eq 3.18) */
    double com_L0[AH_NUM_BODIES * 3]; /* ^L0 r_Bi, body CoMs in {L0} [m] */
    double com_W[AH_NUM_BODIES * 3];  /* ^W r_Bi (eqs 3.40-3.41) [m] */
    double hook_L0[3];                /* hook position in {L0} [m] */
    double hook_W[3];                 /* hook position in {W} [m] */
    double axis_L0[AH_NUM_JOINTS * 3];/* ^L0 Z_Jj, joint axes in {L0} (eq 3.34) */
    double Jt_L0[AH_NUM_BODIES * 6];  /* ^L0 J_t,i, 3x2 row-major per body: CoM velocity rel. {L0} = J theta_dot (eqs 3.36-3.38) */
    double Jw_L0[AH_NUM_BODIES * 6];  /* ^L0 J_w,i, 3x2 per body: angular velocity rel. {L0} (eqs 3.33, 3.35) */
    double Jt_hook_L0[6];             /* hook velocity rel. {L0} = Jt_hook_L0 theta_dot, 3x2 */
} ah_kin_t;

/* Every frame, CoM and fixed-base Jacobian at configuration xi. */
int ah_kinematics(const ah_vehicle_t *p, const double xi[9], ah_kin_t *k);

/* The thesis's system Jacobian (eqs 3.48-3.50), 21 x 9 row-major, v = J xi_dot with
 * v = [^W r_dot_B0; ^W r_dot_B1; ^W r_dot_B2; [0; ^W omega_B0]; [0; ^W omega_B1]; [0; ^W omega_B2]]
 * (eq 3.47): rows 0-8 are J_t,i (eq 3.49), rows 9-20 the 4-row J_w,i (eq 3.50) whose
 * quaternion block 2 [q]_(x)^T equals 2 [q*]_R in the Hamilton convention (docs/conventions.md)
 * ([0; omega_W] = 2 q_dot (x) q*); its first row 2 q^T q_dot is 0 on |q| = 1. */
int ah_system_jacobian_xi(const ah_vehicle_t *p, const double xi[9], double J[189]);

/* The same velocities from nu, 18 x 8 row-major: rows 3i..3i+2 the world velocity of
 * CoM i, rows 9+3i..9+3i+2 the world angular velocity of body i. */
int ah_system_jacobian_nu(const ah_vehicle_t *p, const double xi[9], double J[144]);

/* Hook point, 6 x 8 row-major: [^W r_dot_hook; ^W omega_L2] = J nu. */
int ah_hook_jacobian_nu(const ah_vehicle_t *p, const double xi[9], double J[48]);

#ifdef __cplusplus
}
#endif
#endif /* AH_KINEMATICS_H */
