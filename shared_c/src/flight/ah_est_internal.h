/* ah_est_internal.h — helpers shared by the estimator's source files (not part of
 * the public, cffi-visible interface). */
#ifndef AH_EST_INTERNAL_H
#define AH_EST_INTERNAL_H

#include "aerohook/ah_est.h"

/* All 39 sigma points of the error state about e->x (attitude part zero) into
 * e->chi (square root in the order of ah_est.h, factor in e->L) and their attitudes
 * q_hat (x) dq(chi_att) (eq 5.25) into e->qsig. Repairs P when it is not positive
 * definite (counted in e->cov_repairs). */
int ah_est_sigma(ah_est_t *e, const ah_est_params_t *p);

/* Unscented measurement update (eqs 5.19c-g) for an m-dimensional measurement whose
 * predicted sigma points are zsig (AH_EST_NSIG x m), measurement z, diagonal noise
 * variances r, gate threshold (ignored when gating is off) and sensor index for the
 * statistics. Ends with the USQUE reset (eq 5.30). */
int ah_est_ut_update(ah_est_t *e, const ah_est_params_t *p, int m, const double *zsig, const double *z,
                     const double *r, double gate, int sensor);

/* Kalman update for a measurement that is a sub-vector of the error state,
 * z = x[idx] + noise: exactly what the unscented update gives for a linear h
 * (the UT reproduces P H^T and H P H^T for linear maps) at a fraction of the cost. */
int ah_est_linear_update(ah_est_t *e, const ah_est_params_t *p, int m, const int *idx, const double *z,
                         const double *r, double gate, int sensor);

/* Marks an input rejected: counts it and sets the fault bit. Returns status. */
int ah_est_reject_input(ah_est_t *e, int sensor, int status);

#endif /* AH_EST_INTERNAL_H */
