/* ah_math.c — vector, 3x3 and small dense linear algebra (see ah_math.h).
 * Plain loops on purpose: the sizes are tiny and fixed, and -Os on the Cortex-M7
 * keeps them compact; the FPU is double precision (fpv5-d16). */
#include "aerohook/ah_math.h"

#include <math.h>

void ah_v3_set(double out[3], double x, double y, double z) { out[0] = x; out[1] = y; out[2] = z; }
void ah_v3_copy(const double a[3], double out[3]) { out[0] = a[0]; out[1] = a[1]; out[2] = a[2]; }

void ah_v3_add(const double a[3], const double b[3], double out[3])
{
    out[0] = a[0] + b[0]; out[1] = a[1] + b[1]; out[2] = a[2] + b[2];
}

void ah_v3_sub(const double a[3], const double b[3], double out[3])
{
    out[0] = a[0] - b[0]; out[1] = a[1] - b[1]; out[2] = a[2] - b[2];
}

void ah_v3_scale(const double a[3], double s, double out[3])
{
    out[0] = s * a[0]; out[1] = s * a[1]; out[2] = s * a[2];
}

void ah_v3_axpy(const double a[3], double s, const double b[3], double out[3])
{
    out[0] = a[0] + s * b[0]; out[1] = a[1] + s * b[1]; out[2] = a[2] + s * b[2];
}

double ah_v3_dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void ah_v3_cross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

double ah_v3_norm(const double a[3]) { return sqrt(ah_v3_dot(a, a)); }

void ah_m3_identity(double out[9])
{
    int i;
    for (i = 0; i < 9; ++i) out[i] = (i % 4 == 0) ? 1.0 : 0.0;
}

/* eq 3.13 */
void ah_m3_skew(const double x[3], double out[9])
{
    out[0] = 0.0;   out[1] = -x[2]; out[2] = x[1];
    out[3] = x[2];  out[4] = 0.0;   out[5] = -x[0];
    out[6] = -x[1]; out[7] = x[0];  out[8] = 0.0;
}

void ah_m3_transpose(const double a[9], double out[9])
{
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j) out[j * 3 + i] = a[i * 3 + j];
}

void ah_m3_mul(const double a[9], const double b[9], double out[9])
{
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j)
            out[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
}

void ah_m3_tmul(const double a[9], const double b[9], double out[9])
{
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < 3; ++j)
            out[i * 3 + j] = a[i] * b[j] + a[3 + i] * b[3 + j] + a[6 + i] * b[6 + j];
}

void ah_m3_mulv(const double a[9], const double v[3], double out[3])
{
    int i;
    for (i = 0; i < 3; ++i) out[i] = a[i * 3] * v[0] + a[i * 3 + 1] * v[1] + a[i * 3 + 2] * v[2];
}

void ah_m3_tmulv(const double a[9], const double v[3], double out[3])
{
    int i;
    for (i = 0; i < 3; ++i) out[i] = a[i] * v[0] + a[3 + i] * v[1] + a[6 + i] * v[2];
}

static int dim_ok(int n) { return n >= 1 && n <= AH_MAT_MAX; }

/* c (n x p) = sum over k < m of A(i, k) B(k, j), where A(i, k) = a[i * ai + k * ak] and
 * B(k, j) = b[k * bk + j * bj]: the strides say whether a factor is read transposed */
static int mat_mul_strided(const double *a, int ai, int ak, const double *b, int bk, int bj, double *c, int n,
                           int m, int p)
{
    int i, j, k;
    if (!a || !b || !c || !dim_ok(n) || !dim_ok(m) || !dim_ok(p)) return AH_ERR_ARG;
    for (i = 0; i < n; ++i)
        for (j = 0; j < p; ++j) {
            double s = 0.0;
            for (k = 0; k < m; ++k) s += a[i * ai + k * ak] * b[k * bk + j * bj];
            c[i * p + j] = s;
        }
    return AH_OK;
}

int ah_mat_mul(const double *a, const double *b, double *c, int n, int m, int p)
{
    return mat_mul_strided(a, m, 1, b, p, 1, c, n, m, p);
}

int ah_mat_tmul(const double *a, const double *b, double *c, int m, int n, int p)
{
    return mat_mul_strided(a, 1, n, b, p, 1, c, n, m, p);
}

int ah_mat_mult(const double *a, const double *b, double *c, int n, int m, int p)
{
    return mat_mul_strided(a, m, 1, b, 1, m, c, n, m, p);
}

/* Cholesky-Banachiewicz, row by row. The factor is built in a scratch copy so a
 * failure leaves the caller's matrix as it was (it can then be repaired and retried). */
int ah_chol(double *a, int n)
{
    double l[AH_MAT_MAX * AH_MAT_MAX];
    int i, j, k;
    if (!a || !dim_ok(n)) return AH_ERR_ARG;
    for (i = 0; i < n; ++i) {
        for (j = 0; j <= i; ++j) {
            double s = a[i * n + j];
            for (k = 0; k < j; ++k) s -= l[i * n + k] * l[j * n + k];
            if (i == j) {
                /* !(s > 0) also catches NaN */
                if (!(s > 0.0) || !isfinite(s)) return AH_ERR_NOT_PD;
                l[i * n + i] = sqrt(s);
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    for (i = 0; i < n; ++i)
        for (j = 0; j < n; ++j) a[i * n + j] = (j <= i) ? l[i * n + j] : 0.0;
    return AH_OK;
}

int ah_trsv_lower(const double *l, int n, const double *b, double *x)
{
    int i, k;
    if (!l || !b || !x || !dim_ok(n)) return AH_ERR_ARG;
    for (i = 0; i < n; ++i) {
        double s = b[i];
        for (k = 0; k < i; ++k) s -= l[i * n + k] * x[k];
        if (l[i * n + i] == 0.0) return AH_ERR_SINGULAR;
        x[i] = s / l[i * n + i];
    }
    return AH_OK;
}

int ah_trsv_lower_t(const double *l, int n, const double *b, double *x)
{
    int i, k;
    if (!l || !b || !x || !dim_ok(n)) return AH_ERR_ARG;
    for (i = n - 1; i >= 0; --i) {
        double s = b[i];
        for (k = i + 1; k < n; ++k) s -= l[k * n + i] * x[k];
        if (l[i * n + i] == 0.0) return AH_ERR_SINGULAR;
        x[i] = s / l[i * n + i];
    }
    return AH_OK;
}

int ah_chol_solve(const double *l, int n, const double *b, double *x)
{
    int st = ah_trsv_lower(l, n, b, x);
    if (st != AH_OK) return st;
    return ah_trsv_lower_t(l, n, x, x);
}

int ah_syr(double *a, int n, double alpha, const double *x)
{
    int i, j;
    if (!a || !x || !dim_ok(n)) return AH_ERR_ARG;
    for (i = 0; i < n; ++i) {
        double ax = alpha * x[i];
        for (j = 0; j < n; ++j) a[i * n + j] += ax * x[j];
    }
    return AH_OK;
}

int ah_symmetrize(double *a, int n)
{
    int i, j;
    if (!a || !dim_ok(n)) return AH_ERR_ARG;
    for (i = 0; i < n; ++i)
        for (j = i + 1; j < n; ++j) {
            double s = 0.5 * (a[i * n + j] + a[j * n + i]);
            a[i * n + j] = s;
            a[j * n + i] = s;
        }
    return AH_OK;
}

/* Branch-free: x * 0 is +-0 for a finite x and NaN for NaN or +-Inf, and a NaN stays
 * in the sum (IEEE 754; the build has no -ffast-math), so one compare at the end. */
int ah_all_finite(const double *x, int n)
{
    double z = 0.0;
    int i;
    if (!x || n < 0) return 0;
    for (i = 0; i < n; ++i) z += x[i] * 0.0;
    return z == z;
}
