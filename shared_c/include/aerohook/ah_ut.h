/* ah_ut.h — the scaled unscented transform (thesis section 5.2.1, eqs 5.7-5.12).
 *
 * A reusable module with no filter knowledge: weights from (alpha, beta, kappa),
 * 2n+1 sigma points from a mean and a covariance (Cholesky square root), and the
 * weighted mean / covariance / cross-covariance of transformed points. Storage is
 * row-major; sigma point i is row i of a (2n+1) x n array. Nothing allocates.
 *
 * Erratum: thesis eq 5.10c prints W_i = 1/(2(n + kappa)); the weights only sum to
 * one (eq 5.7a) with W_i = 1/(2(n + lambda)), which is what van der Merwe's scaled
 * UT (the thesis's ref [27]) uses and what is implemented here. */
#ifndef AH_UT_H
#define AH_UT_H

#include "aerohook/ah_common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AH_UT_MAX_N 24       /* = AH_MAT_MAX */
#define AH_UT_MAX_SIGMA 49   /* 2 * AH_UT_MAX_N + 1 */

typedef struct {
    int n;          /* dimension of the transformed variable */
    double lambda;  /* eq 5.9: alpha^2 (n + kappa) - n */
    double gamma;   /* sqrt(n + lambda), the sigma-point spread of eq 5.8 */
    double wm0;     /* eq 5.10a */
    double wc0;     /* eq 5.10b */
    double wi;      /* eq 5.10c (corrected), i = 1..2n */
} ah_ut_weights_t;

/* Weights of the scaled UT. AH_ERR_ARG unless 1 <= n <= AH_UT_MAX_N, alpha > 0 and
 * n + lambda > 0. */
int ah_ut_weights(int n, double alpha, double beta, double kappa, ah_ut_weights_t *w);
/* Sigma points of eq 5.8: chi ((2n+1) x n) from mean x (n) and covariance p (n x n).
 * l (n x n) receives the lower Cholesky factor of p. AH_ERR_NOT_PD (chi untouched)
 * when p is not positive definite. */
int ah_ut_sigma_points(const ah_ut_weights_t *w, const double *x, const double *p, double *l, double *chi);
/* Weighted mean and covariance of m-dimensional points y ((2n+1) x m), eq 5.12.
 * pyy may be NULL when only the mean is wanted. */
int ah_ut_mean_cov(const ah_ut_weights_t *w, int m, const double *y, double *ymean, double *pyy);
/* Covariance of points y ((2n+1) x m) about a given mean ymean (pyy m x m): for
 * quantities whose mean is formed differently (e.g. wrapped angles). */
int ah_ut_cov_about(const ah_ut_weights_t *w, int m, const double *y, const double *ymean, double *pyy);
/* Cross-covariance of eq 5.16: pxy (nx x m) = sum W_i (x_i - xmean)(y_i - ymean)^T,
 * x ((2n+1) x nx), y ((2n+1) x m). */
int ah_ut_cross_cov(const ah_ut_weights_t *w, int nx, const double *x, const double *xmean,
                    int m, const double *y, const double *ymean, double *pxy);

#ifdef __cplusplus
}
#endif
#endif /* AH_UT_H */
