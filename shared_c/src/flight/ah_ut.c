/* ah_ut.c — scaled unscented transform, eqs 5.7-5.12 (see ah_ut.h). */
#include "aerohook/ah_ut.h"

#include <math.h>

#include "aerohook/ah_math.h"

int ah_ut_weights(int n, double alpha, double beta, double kappa, ah_ut_weights_t *w)
{
    double lam;
    if (!w || n < 1 || n > AH_UT_MAX_N || !(alpha > 0.0) || !isfinite(beta) || !isfinite(kappa))
        return AH_ERR_ARG;
    lam = alpha * alpha * (n + kappa) - n; /* eq 5.9 */
    if (!(n + lam > 0.0)) return AH_ERR_ARG;
    w->n = n;
    w->lambda = lam;
    w->gamma = sqrt(n + lam);
    w->wm0 = lam / (n + lam);                           /* eq 5.10a */
    w->wc0 = lam / (n + lam) + (1.0 - alpha * alpha + beta); /* eq 5.10b */
    w->wi = 1.0 / (2.0 * (n + lam));                    /* eq 5.10c, corrected */
    return AH_OK;
}

int ah_ut_sigma_points(const ah_ut_weights_t *w, const double *x, const double *p, double *l, double *chi)
{
    int n, i, j, st;
    if (!w || !x || !p || !l || !chi) return AH_ERR_ARG;
    n = w->n;
    for (i = 0; i < n * n; ++i) l[i] = p[i];
    st = ah_chol(l, n);
    if (st != AH_OK) return st;
    for (j = 0; j < n; ++j) chi[j] = x[j]; /* eq 5.8a */
    /* column i of L gives points i+1 (eq 5.8b) and n+i+1 (eq 5.8c) */
    for (i = 0; i < n; ++i) {
        double *plus = chi + (1 + i) * n, *minus = chi + (1 + n + i) * n;
        for (j = 0; j < n; ++j) {
            double d = w->gamma * l[j * n + i];
            plus[j] = x[j] + d;
            minus[j] = x[j] - d;
        }
    }
    return AH_OK;
}

int ah_ut_cov_about(const ah_ut_weights_t *w, int m, const double *y, const double *ymean, double *pyy)
{
    int npts, k, i, j;
    double d[AH_UT_MAX_N];
    if (!w || !y || !ymean || !pyy || m < 1 || m > AH_UT_MAX_N) return AH_ERR_ARG;
    npts = 2 * w->n + 1;
    for (i = 0; i < m * m; ++i) pyy[i] = 0.0;
    for (k = 0; k < npts; ++k) {
        double wk = k == 0 ? w->wc0 : w->wi;
        for (i = 0; i < m; ++i) d[i] = y[k * m + i] - ymean[i];
        /* lower triangle only, mirrored below: keeps the result exactly symmetric */
        for (i = 0; i < m; ++i) {
            double wd = wk * d[i];
            for (j = 0; j <= i; ++j) pyy[i * m + j] += wd * d[j];
        }
    }
    for (i = 0; i < m; ++i)
        for (j = 0; j < i; ++j) pyy[j * m + i] = pyy[i * m + j];
    return AH_OK;
}

int ah_ut_mean_cov(const ah_ut_weights_t *w, int m, const double *y, double *ymean, double *pyy)
{
    int npts, k, i;
    if (!w || !y || !ymean || m < 1 || m > AH_UT_MAX_N) return AH_ERR_ARG;
    npts = 2 * w->n + 1;
    for (i = 0; i < m; ++i) ymean[i] = w->wm0 * y[i]; /* eq 5.12a */
    for (k = 1; k < npts; ++k)
        for (i = 0; i < m; ++i) ymean[i] += w->wi * y[k * m + i];
    if (!pyy) return AH_OK;
    return ah_ut_cov_about(w, m, y, ymean, pyy); /* eq 5.12b */
}

int ah_ut_cross_cov(const ah_ut_weights_t *w, int nx, const double *x, const double *xmean,
                    int m, const double *y, const double *ymean, double *pxy)
{
    int npts, k, i, j;
    double dy[AH_UT_MAX_N];
    if (!w || !x || !xmean || !y || !ymean || !pxy || nx < 1 || nx > AH_UT_MAX_N || m < 1 || m > AH_UT_MAX_N)
        return AH_ERR_ARG;
    npts = 2 * w->n + 1;
    for (i = 0; i < nx * m; ++i) pxy[i] = 0.0;
    for (k = 0; k < npts; ++k) {
        double wk = k == 0 ? w->wc0 : w->wi;
        for (j = 0; j < m; ++j) dy[j] = wk * (y[k * m + j] - ymean[j]);
        for (i = 0; i < nx; ++i) {
            double dx = x[k * nx + i] - xmean[i];
            for (j = 0; j < m; ++j) pxy[i * m + j] += dx * dy[j];
        }
    }
    return AH_OK;
}
