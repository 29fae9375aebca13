/* test_dyn_batch.c — ah_frames_md against ah_kinematics' T_W (an independent chain:
 * it multiplies the DH transforms of the vehicle itself), the batch loops row for
 * row against the single *_md calls (to rounding: the batch may be vectorised with
 * FMA) and against ah_dyn_rows over several blocks with rows the vector loop hands
 * back (a huge angle, a zero quaternion, a NaN), a bad row reported and skipped, bad
 * arguments refused (ah_frames_batch too), the batch cut into parts (ah_*_batch_part)
 * bit for bit the whole; host and Cortex-M7. */
#include "ah_test.h"
#include "ah_test_vehicle.h"

#include "aerohook/ah_dyn_batch.h"
#include "aerohook/ah_kinematics.h"

#include <string.h>

#define NB 6
#define NR 37 /* two full blocks of 16 and a partial one */

/* |a - b| <= rtol * max(1, max |b|) over n values */
static int near_rel(const double *a, const double *b, int n, double rtol)
{
    double scale = 1.0, worst = 0.0;
    int i;
    for (i = 0; i < n; ++i) {
        scale = fabs(b[i]) > scale ? fabs(b[i]) : scale;
        worst = fabs(a[i] - b[i]) > worst ? fabs(a[i] - b[i]) : worst;
    }
    return worst <= rtol * scale;
}

/* NR rows over several blocks: the batch against n single calls (ah_dyn_rows) */
/* the batch of f over rows k0 .. k0+n-1 as a part of a batch of n_all rows */
static int part(int f, const ah_dyn_model_t *m, long k0, long n, long n_all, const double *xi, const double *nu,
                const double *u, double *out, long *bad)
{
    long w = f <= AH_DYN_ROWS_RNEA ? 8 : 64;
    xi += 9 * k0;
    out += w * k0;
    if (f == AH_DYN_ROWS_ABA) return ah_aba_batch_part(m, n, n_all, xi, nu + 8 * k0, u + 8 * k0, out, bad);
    if (f == AH_DYN_ROWS_RNEA) return ah_rnea_batch_part(m, n, n_all, xi, nu + 8 * k0, u + 8 * k0, out, bad);
    if (f == AH_DYN_ROWS_CRBA) return ah_mass_matrix_batch_part(m, n, n_all, xi, out, bad);
    return ah_frames_batch_part(m, n, n_all, xi, out, bad);
}

/* the batch cut into parts on whole blocks (as threads cut it), each told the batch is
 * much larger (on x86-64 GCC: streaming stores for every part): the same bits, the
 * same refusals, the failing row counted from the part's start */
static void parts_vs_batch(int f, const ah_dyn_model_t *m, const double *xi, const double *nu, const double *u,
                           const double *whole)
{
#if defined(__GNUC__)
    static double c[64 * NR] __attribute__((aligned(64))); /* rows 16-byte aligned: streamed on x86-64 */
#else
    static double c[64 * NR];
#endif
    static const long cut[4] = {0, 16, 32, NR};
    const long big = 1L << 20; /* 8 or 64 values a row: 8 MiB or more in all */
    long bad, k;
    int i, st;
    for (k = 0; k < 64 * NR; ++k) c[k] = 42.0;
    for (i = 0; i < 3; ++i) {
        st = part(f, m, cut[i], cut[i + 1] - cut[i], big, xi, nu, u, c, &bad);
        if (i == 1) AH_CHECK(st == AH_ERR_SINGULAR && bad == 20 - 16);
        else if (i == 2 && f <= AH_DYN_ROWS_RNEA) AH_CHECK(st < 0 && bad == 33 - 32); /* the NaN */
        else AH_CHECK(st == AH_OK && bad == -1);
    }
    AH_CHECK(memcmp(c, whole, sizeof c) == 0);
    AH_CHECK(part(f, m, 0, NR, 0, xi, nu, u, c, &bad) == AH_ERR_SINGULAR && bad == 20); /* n_all < n: n */
    AH_CHECK(memcmp(c, whole, sizeof c) == 0);
}

static void batch_vs_rows(const ah_dyn_model_t *m)
{
    static double xi[9 * NR], nu[8 * NR], u[8 * NR], a[64 * NR], b[64 * NR];
    long bad_a, bad_b;
    int k, i, f;
    for (k = 0; k < NR; ++k) {
        for (i = 0; i < 9; ++i) xi[9 * k + i] = sin(1.3 * k + 0.7 * i) * (i >= 7 ? 4.0 : 1.0);
        for (i = 0; i < 8; ++i) {
            nu[8 * k + i] = cos(0.9 * k + 1.1 * i) * 3.0;
            u[8 * k + i] = sin(0.4 * k - 0.3 * i) * 2.0 + (i == 2 ? 15.0 : 0.0);
        }
    }
    xi[9 * 5 + 8] = 3.0e5;                                            /* libm's sine: the single call */
    xi[9 * 20 + 3] = xi[9 * 20 + 4] = xi[9 * 20 + 5] = xi[9 * 20 + 6] = 0.0; /* singular */
    nu[8 * 33 + 2] = NAN;                                             /* refused (ABA, RNEA) */
    for (f = AH_DYN_ROWS_ABA; f <= AH_DYN_ROWS_FRAMES; ++f) {
        int w = f <= AH_DYN_ROWS_RNEA ? 8 : 64, st_a, st_b;
        for (k = 0; k < 64 * NR; ++k) a[k] = b[k] = 42.0;
        st_b = ah_dyn_rows(f, m, NR, xi, nu, u, b, &bad_b);
        if (f == AH_DYN_ROWS_ABA) st_a = ah_aba_batch(m, NR, xi, nu, u, a, &bad_a);
        else if (f == AH_DYN_ROWS_RNEA) st_a = ah_rnea_batch(m, NR, xi, nu, u, a, &bad_a);
        else if (f == AH_DYN_ROWS_CRBA) st_a = ah_mass_matrix_batch(m, NR, xi, a, &bad_a);
        else st_a = ah_frames_batch(m, NR, xi, a, &bad_a);
        AH_CHECK(st_a == AH_ERR_SINGULAR && st_b == st_a && bad_a == 20 && bad_b == 20);
        for (k = 0; k < NR; ++k) AH_CHECK(near_rel(a + w * k, b + w * k, w, 1e-12));
        AH_CHECK_NEAR(a[w * 20], 42.0, 0.0);                          /* untouched */
        AH_CHECK(a[w * 5] != 42.0);                                   /* computed by the single call */
        if (f <= AH_DYN_ROWS_RNEA) AH_CHECK_NEAR(a[w * 33], 42.0, 0.0); /* the NaN row: untouched */
        parts_vs_batch(f, m, xi, nu, u, a);
    }
    AH_CHECK(ah_dyn_rows(4, m, NR, xi, nu, u, a, &bad_a) == AH_ERR_ARG && bad_a == -1);
    AH_CHECK(ah_dyn_rows(AH_DYN_ROWS_ABA, m, NR, xi, 0, u, a, 0) == AH_ERR_ARG);
}

static void states(double *xi, double *nu, double *u)
{
    int k, i;
    for (k = 0; k < NB; ++k) {
        double *x = xi + 9 * k, n;
        x[0] = 0.1 * k;
        x[1] = -0.2 + 0.05 * k;
        x[2] = 1.0;
        x[3] = 0.9;
        x[4] = 0.1 * k;
        x[5] = -0.2;
        x[6] = 0.05 * (k - 2);
        n = sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6]);
        for (i = 3; i < 7; ++i) x[i] /= n;
        x[7] = -1.2 + 0.5 * k;
        x[8] = 0.8 - 0.3 * k;
        for (i = 0; i < 8; ++i) {
            nu[8 * k + i] = 0.1 * (i - 3) + 0.02 * k;
            u[8 * k + i] = (i == 2 ? 15.0 : 0.05 * (i - k));
        }
    }
}

void ah_suite_dyn_batch(void)
{
    ah_vehicle_t p;
    ah_dyn_model_t m;
    ah_kin_t kin;
    double xi[9 * NB], nu[8 * NB], u[8 * NB], out[8 * NB], back[8 * NB], one[8], M[64 * NB], M1[64], T[64];
    double TB[64 * NB];
    long bad;
    int k;
    ah_test_spec_vehicle(&p);
    AH_CHECK(ah_dyn_model_from_vehicle(&p, &m) == AH_OK);
    states(xi, nu, u);

    for (k = 0; k < NB; ++k) {
        AH_CHECK(ah_frames_md(&m, xi + 9 * k, T) == AH_OK);
        AH_CHECK(ah_kinematics(&p, xi + 9 * k, &kin) == AH_OK);
        AH_CHECK_ARRAY_NEAR(T, kin.T_W, 64, 1e-13);
    }

    AH_CHECK(ah_aba_batch(&m, NB, xi, nu, u, out, &bad) == AH_OK && bad == -1);
    AH_CHECK(ah_rnea_batch(&m, NB, xi, nu, out, back, &bad) == AH_OK && bad == -1);
    AH_CHECK(ah_mass_matrix_batch(&m, NB, xi, M, &bad) == AH_OK && bad == -1);
    AH_CHECK(ah_frames_batch(&m, NB, xi, TB, &bad) == AH_OK && bad == -1);
    for (k = 0; k < NB; ++k) {
        AH_CHECK(ah_frames_md(&m, xi + 9 * k, T) == AH_OK);
        AH_CHECK(near_rel(TB + 64 * k, T, 64, 1e-13));
        AH_CHECK(ah_aba_md(&m, xi + 9 * k, nu + 8 * k, u + 8 * k, one) == AH_OK);
        AH_CHECK(near_rel(out + 8 * k, one, 8, 1e-13));
        AH_CHECK_ARRAY_NEAR(back + 8 * k, u + 8 * k, 8, 1e-9); /* RNEA(ABA(u)) = u */
        AH_CHECK(ah_mass_matrix_md(&m, xi + 9 * k, M1) == AH_OK);
        AH_CHECK(near_rel(M + 64 * k, M1, 64, 1e-13));
    }

    /* row 3 non-finite: its output untouched, the others computed, the row named */
    for (k = 0; k < 8 * NB; ++k) out[k] = 42.0;
    xi[9 * 3 + 1] = NAN;
    AH_CHECK(ah_aba_batch(&m, NB, xi, nu, u, out, &bad) == AH_ERR_NONFINITE && bad == 3);
    AH_CHECK_NEAR(out[8 * 3], 42.0, 0.0);
    AH_CHECK(ah_aba_md(&m, xi + 9 * 4, nu + 8 * 4, u + 8 * 4, one) == AH_OK);
    AH_CHECK(near_rel(out + 8 * 4, one, 8, 1e-13));
    AH_CHECK(ah_frames_md(&m, xi + 9 * 3, T) == AH_ERR_NONFINITE);
    for (k = 0; k < 64 * NB; ++k) TB[k] = 42.0;
    AH_CHECK(ah_frames_batch(&m, NB, xi, TB, &bad) == AH_ERR_NONFINITE && bad == 3);
    AH_CHECK_NEAR(TB[64 * 3 + 5], 42.0, 0.0);
    AH_CHECK(ah_frames_md(&m, xi + 9 * 5, T) == AH_OK);
    AH_CHECK(near_rel(TB + 64 * 5, T, 64, 1e-13));

    AH_CHECK(ah_aba_batch(&m, -1, xi, nu, u, out, &bad) == AH_ERR_ARG);
    AH_CHECK(ah_rnea_batch(0, NB, xi, nu, u, out, 0) == AH_ERR_ARG);
    AH_CHECK(ah_mass_matrix_batch(&m, 0, 0, 0, &bad) == AH_OK && bad == -1);
    AH_CHECK(ah_frames_md(&m, 0, T) == AH_ERR_ARG);
    AH_CHECK(ah_frames_batch(&m, NB, xi, 0, &bad) == AH_ERR_ARG && bad == -1);
    batch_vs_rows(&m);
}
