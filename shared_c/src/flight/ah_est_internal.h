/* ah_est_internal.h — helpers shared by the estimator's source files (not part of
 * the public, cffi-visible interface). */
#ifndef AH_EST_INTERNAL_H
#define AH_EST_INTERNAL_H

#include "aerohook/ah_est.h"

/* The centre and the sigma points of the leading ncols columns of the square root
 * (order of ah_est.h, factor in e->L) about e->x (attitude part zero): 1 + 2 ncols
 * points (centre, + columns, - columns) into e->chi, their attitudes q_hat (x)
 * dq(chi_att) (eq 5.25) into e->qsig, for a measurement that does not depend on the
 * factor rows past ncols (ncols = AH_EST_N: all 39). All of P is factored and so
 * checked positive definite (repaired when not, counted in e->cov_repairs). */
int ah_est_sigma_cols(ah_est_t *e, const ah_est_params_t *p, int ncols);

/* The order of the rows and columns of the square root (ah_est.h): ah_est_perm[i]
 * is the error-state index of factor row i. */
extern const int ah_est_perm[AH_EST_N];
/* Columns 0..ncols-1 of the factor into e->L, repairing P (as ah_est_sigma_cols) when its
 * leading block is not positive definite. ncols = AH_EST_N also checks all of P. */
int ah_est_factor(ah_est_t *e, int ncols);

/* For a measurement of the attitude alone: the 1 + 2 ncols (ncols <= 3) sigma
 * points of the leading columns (centre, + columns, - columns) into e->chi and their
 * attitudes into e->qsig; every other point has the centre's attitude. */
int ah_est_sigma_lead(ah_est_t *e, const ah_est_params_t *p, int ncols);
/* Unscented measurement update (eqs 5.19c-g) for an m-dimensional measurement that
 * depends on the leading ncols factor rows alone, from its predicted values zsig at
 * the points of ah_est_sigma_cols or (ncols <= 3) ah_est_sigma_lead: the same numbers
 * as the 39-point update (the other points repeat the centre's value). z the
 * measurement, r the diagonal noise variances, gate the gate threshold (ignored when
 * gating is off), sensor the index for the statistics. Ends with the USQUE reset
 * (eq 5.30). Pxz is built from the factor's columns: the deviations chi_i - x are
 * +-gamma l_j exactly, so the rows of states the measurement does not see stay
 * exactly zero (z_j+ = z_j- bit for bit), where (x + d) - x would leave rounding noise
 * that couples them (the joints) to the body for good. */
int ah_est_ut_update_lead(ah_est_t *e, const ah_est_params_t *p, int ncols, int m, const double *zsig,
                          const double *z, const double *r, double gate, int sensor);

/* GRP of the rotation a^-1 (x) b (eqs 5.27, 5.21), w >= 0. */
void ah_est_grp_between(const double a[4], const double b[4], const ah_est_params_t *p, double out[3]);
/* Commit a new mean xnew (P already updated) with the attitude error folded into
 * qbase (eq 5.30), biases clamped, counted as accepted for sensor. */
int ah_est_commit(ah_est_t *e, const ah_est_params_t *p, const double qbase[4], const double *xnew, int sensor);

/* Kalman update for a measurement that is a sub-vector of the error state,
 * z = x[idx] + noise: exactly what the unscented update gives for a linear h
 * (the UT reproduces P H^T and H P H^T for linear maps) at a fraction of the cost. */
int ah_est_linear_update(ah_est_t *e, const ah_est_params_t *p, int m, const int *idx, const double *z,
                         const double *r, double gate, int sensor);

/* Where a camera frame was exposed, relative to the current state: T = now - s [s],
 * Dq the body rotation since (q_s = q (x) Dq^-1), and, when exact (the recorded IMU
 * history of ah_est_history.h), p_s = p - v T + D with Tint = sum dt_j sum_{i>=j} dt_i.
 * Not exact: the first-order prediction p - v T, the measurement carried forward
 * with the last bias-corrected rate (Dq unused). */
typedef struct {
    int exact;
    double T, D[3], Dq[4], Tint;
} ah_est_cam_delay_t;

/* The camera update proper (inputs already checked): relock and statistics included. */
int ah_est_camera_fuse(ah_est_t *e, const ah_est_params_t *p, const double p_WC[3], const double q_WC[4],
                       const ah_est_cam_delay_t *d);
/* Finite, in range, unit quaternion: AH_OK, else rejected (counted) with the status. */
int ah_est_camera_check(ah_est_t *e, const ah_est_params_t *p, const double p_WC[3], const double q_WC[4], double age);
/* Body pose -> camera pose through the fixed transform. */
void ah_est_body_to_camera(const ah_est_params_t *p, const double p_W[3], const double q_WB[4], double p_WC[3],
                           double q_WC[4]);

/* Marks an input rejected: counts it and sets the fault bit. Returns status. */
int ah_est_reject_input(ah_est_t *e, int sensor, int status);

#endif /* AH_EST_INTERNAL_H */
