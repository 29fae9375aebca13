/* ah_dyn_batch.c — row loops over the *_md dynamics (see ah_dyn_batch.h). */
#include "aerohook/ah_dyn_batch.h"

#include "ah_spatial.h"

/* T = [R p; 0 1] row-major from a 3x3 R and p */
static void tf_set(const double R[9], const double p[3], double T[16])
{
    int i, j;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            T[4 * i + j] = R[3 * i + j];
        }
        T[4 * i + 3] = p[i];
        T[12 + i] = 0.0;
    }
    T[15] = 1.0;
}

/* C = A * [R p; 0 1] for rigid transforms (the last row of A is [0 0 0 1]) */
static void tf_mul_rp(const double A[16], const double R[9], const double p[3], double C[16])
{
    int i, j, k;
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            double s = 0.0;
            for (k = 0; k < 3; ++k) {
                s += A[4 * i + k] * R[3 * k + j];
            }
            C[4 * i + j] = s;
        }
        C[4 * i + 3] = A[4 * i + 0] * p[0] + A[4 * i + 1] * p[1] + A[4 * i + 2] * p[2] + A[4 * i + 3];
        C[12 + i] = 0.0;
    }
    C[15] = 1.0;
}

int ah_frames_md(const ah_dyn_model_t *m, const double xi[9], double T_W[64])
{
    ah_dyn_pose_t ps;
    int st, k;
    if (m == 0 || xi == 0 || T_W == 0) {
        return AH_ERR_ARG;
    }
    st = ah_dyn_pose(m, xi, &ps); /* finiteness, unit quaternion, R_fix Rot_z(theta) per joint */
    if (st != AH_OK) {
        return st;                /* the only failure: T_W is untouched */
    }
    tf_set(ps.R, xi, T_W);        /* ^W T_B: R(q), r_W (eq 3.18) */
    for (k = 0; k < AH_NUM_JOINTS; ++k) {
        tf_mul_rp(T_W + 16 * k, ps.Rj + 9 * k, ps.pj + 3 * k, T_W + 16 * (k + 1));
    }
    tf_mul_rp(T_W + 16 * AH_NUM_JOINTS, m->hook_R, m->hook_p, T_W + 16 * (AH_NUM_JOINTS + 1));
    return AH_OK;
}

static int first_failure(int st, long row, int *first, long *bad_row)
{
    if (st < 0 && *first == AH_OK) {
        *first = st;
        if (bad_row != 0) {
            *bad_row = row;
        }
    }
    return st;
}

/* out row k = fn(xi row k, a row k, b row k): ah_aba_md, ah_rnea_md */
static int loop3(ah_dyn3_md_fn fn, const ah_dyn_model_t *m, long n, const double *xi, const double *a, const double *b,
                 double *out, long *bad_row)
{
    int first = AH_OK;
    long k;
    if (bad_row != 0) {
        *bad_row = -1;
    }
    if (m == 0 || n < 0 || (n > 0 && (xi == 0 || a == 0 || b == 0 || out == 0))) {
        return AH_ERR_ARG;
    }
    for (k = 0; k < n; ++k) {
        (void)first_failure(fn(m, xi + AH_NQ * k, a + AH_NV * k, b + AH_NV * k, out + AH_NV * k), k, &first,
                            bad_row);
    }
    return first;
}

int ah_aba_batch(const ah_dyn_model_t *m, long n, const double *xi, const double *nu, const double *u_B,
                 double *nu_dot, long *bad_row)
{
    return loop3(ah_aba_md, m, n, xi, nu, u_B, nu_dot, bad_row);
}

int ah_rnea_batch(const ah_dyn_model_t *m, long n, const double *xi, const double *nu, const double *nu_dot,
                  double *u_B, long *bad_row)
{
    return loop3(ah_rnea_md, m, n, xi, nu, nu_dot, u_B, bad_row);
}

typedef int (*dyn1_md_fn)(const ah_dyn_model_t *m, const double xi[9], double out[64]);

/* out row k (out_len values) = fn(xi row k): ah_mass_matrix_md, ah_frames_md */
static int loop1(dyn1_md_fn fn, const ah_dyn_model_t *m, long n, const double *xi, double *out, long out_len,
                 long *bad_row)
{
    int first = AH_OK;
    long k;
    if (bad_row != 0) {
        *bad_row = -1;
    }
    if (m == 0 || n < 0 || (n > 0 && (xi == 0 || out == 0))) {
        return AH_ERR_ARG;
    }
    for (k = 0; k < n; ++k) {
        (void)first_failure(fn(m, xi + AH_NQ * k, out + out_len * k), k, &first, bad_row);
    }
    return first;
}

int ah_mass_matrix_batch(const ah_dyn_model_t *m, long n, const double *xi, double *M, long *bad_row)
{
    return loop1(ah_mass_matrix_md, m, n, xi, M, AH_NV * AH_NV, bad_row);
}

int ah_frames_batch(const ah_dyn_model_t *m, long n, const double *xi, double *T_W, long *bad_row)
{
    return loop1(ah_frames_md, m, n, xi, T_W, 64, bad_row);
}
