/* test_math.c — dense linear algebra against identities that hold exactly
 * (L L^T = A, A x = b, rank-1 updates), plus the failure paths. */
#include "ah_test.h"

#include "aerohook/ah_math.h"

/* Deterministic SPD matrix: A = B B^T + n I with B from a linear congruential sequence. */
static void make_spd(double *a, int n, unsigned seed)
{
    double b[AH_MAT_MAX * AH_MAT_MAX];
    int i;
    for (i = 0; i < n * n; ++i) {
        seed = seed * 1103515245u + 12345u;
        b[i] = ((double)((seed >> 8) & 0xFFFF) / 32768.0) - 1.0;
    }
    ah_mat_mult(b, b, a, n, n, n);
    for (i = 0; i < n; ++i) a[i * n + i] += (double)n;
}

void ah_suite_math(void)
{
    double a[AH_MAT_MAX * AH_MAT_MAX], l[AH_MAT_MAX * AH_MAT_MAX], llt[AH_MAT_MAX * AH_MAT_MAX];
    double x[AH_MAT_MAX], b[AH_MAT_MAX], y[AH_MAT_MAX];
    int n, i;
    for (n = 1; n <= AH_MAT_MAX; n += 3) {
        make_spd(a, n, 17u + (unsigned)n);
        for (i = 0; i < n * n; ++i) l[i] = a[i];
        AH_CHECK(ah_chol(l, n) == AH_OK);
        ah_mat_mult(l, l, llt, n, n, n);
        AH_CHECK_ARRAY_NEAR(llt, a, n * n, 1e-12 * n);
        for (i = 0; i < n; ++i) x[i] = (double)(i + 1) / (double)n;
        ah_mat_mul(a, x, b, n, n, 1);
        AH_CHECK(ah_chol_solve(l, n, b, y) == AH_OK);
        AH_CHECK_ARRAY_NEAR(y, x, n, 1e-12);
        /* A + x x^T through ah_syr equals the product computed directly */
        ah_syr(a, n, 2.0, x);
        ah_mat_mult(x, x, llt, n, 1, n);
        for (i = 0; i < n * n; ++i) llt[i] = 2.0 * llt[i];
        make_spd(l, n, 17u + (unsigned)n);
        for (i = 0; i < n * n; ++i) AH_CHECK_NEAR(a[i], l[i] + llt[i], 1e-12);
    }
    {
        /* an indefinite matrix fails and is left untouched */
        double m[4] = {1.0, 2.0, 2.0, 1.0}, keep[4] = {1.0, 2.0, 2.0, 1.0};
        AH_CHECK(ah_chol(m, 2) == AH_ERR_NOT_PD);
        AH_CHECK_ARRAY_NEAR(m, keep, 4, 0.0);
        m[0] = NAN;
        AH_CHECK(ah_chol(m, 2) == AH_ERR_NOT_PD);
        AH_CHECK(ah_chol(m, 0) == AH_ERR_ARG);
        AH_CHECK(ah_chol(m, AH_MAT_MAX + 1) == AH_ERR_ARG);
    }
    {
        double u[3] = {1.0, 2.0, 3.0}, w[3] = {-2.0, 0.5, 4.0}, c[3], s[9], sw[3];
        ah_v3_cross(u, w, c);
        ah_m3_skew(u, s);
        ah_m3_mulv(s, w, sw);
        AH_CHECK_ARRAY_NEAR(c, sw, 3, 1e-15);
        AH_CHECK_NEAR(ah_v3_dot(c, u), 0.0, 1e-14);
    }
}
