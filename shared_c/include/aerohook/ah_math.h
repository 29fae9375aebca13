/* ah_math.h — 3-vectors, 3x3 matrices and small dense linear algebra.
 *
 * Storage: plain double arrays, matrices row-major (A[i*cols + j]). Sizes are
 * runtime ints bounded by AH_MAT_MAX; nothing allocates. Output arguments may not
 * alias inputs unless a function says so. */
#ifndef AH_MATH_H
#define AH_MATH_H

#include "aerohook/ah_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- 3-vectors ---- */
void ah_v3_set(double out[3], double x, double y, double z);
void ah_v3_copy(const double a[3], double out[3]);
void ah_v3_add(const double a[3], const double b[3], double out[3]);
void ah_v3_sub(const double a[3], const double b[3], double out[3]);
void ah_v3_scale(const double a[3], double s, double out[3]);
/* out = a + s*b */
void ah_v3_axpy(const double a[3], double s, const double b[3], double out[3]);
double ah_v3_dot(const double a[3], const double b[3]);
/* out = a x b; out may alias neither input */
void ah_v3_cross(const double a[3], const double b[3], double out[3]);
double ah_v3_norm(const double a[3]);

/* ---- 3x3 matrices (row-major double[9]) ---- */
void ah_m3_identity(double out[9]);
/* [x]x, the skew-symmetric cross-product matrix, thesis eq 3.13 */
void ah_m3_skew(const double x[3], double out[9]);
void ah_m3_transpose(const double a[9], double out[9]);
/* out = A B */
void ah_m3_mul(const double a[9], const double b[9], double out[9]);
/* out = A^T B */
void ah_m3_tmul(const double a[9], const double b[9], double out[9]);
/* out = A v */
void ah_m3_mulv(const double a[9], const double v[3], double out[3]);
/* out = A^T v */
void ah_m3_tmulv(const double a[9], const double v[3], double out[3]);

/* ---- dense linear algebra, row-major, n,m,p in 1..AH_MAT_MAX ---- */
/* C (n x p) = A (n x m) * B (m x p) */
int ah_mat_mul(const double *a, const double *b, double *c, int n, int m, int p);
/* C (n x p) = A^T B with A stored (m x n), B (m x p) */
int ah_mat_tmul(const double *a, const double *b, double *c, int m, int n, int p);
/* C (n x p) = A B^T with A (n x m), B stored (p x m) */
int ah_mat_mult(const double *a, const double *b, double *c, int n, int m, int p);
/* Lower Cholesky factor of symmetric A (n x n), in place: on AH_OK the lower
 * triangle holds L with A = L L^T and the strict upper triangle is zeroed. Returns
 * AH_ERR_NOT_PD when a pivot is <= 0 or not finite; A is then left unchanged. */
int ah_chol(double *a, int n);
/* Solve L x = b (forward) and L^T x = b (backward) for lower-triangular L; x may alias b. */
int ah_trsv_lower(const double *l, int n, const double *b, double *x);
int ah_trsv_lower_t(const double *l, int n, const double *b, double *x);
/* Solve A x = b given the Cholesky factor L of A; x may alias b. */
int ah_chol_solve(const double *l, int n, const double *b, double *x);
/* Symmetric rank-1 update A += alpha x x^T (full matrix kept symmetric). */
int ah_syr(double *a, int n, double alpha, const double *x);
/* A = (A + A^T)/2 */
int ah_symmetrize(double *a, int n);
/* 1 when every one of the n values is finite, else 0. */
int ah_all_finite(const double *x, int n);

#ifdef __cplusplus
}
#endif
#endif /* AH_MATH_H */
