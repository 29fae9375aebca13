/* ah_dyn_batch.h — entry points on a prebuilt model for callers that pay per call
 * (Python): forward kinematics alone, and the dynamics over N states in one call
 * (row-major arrays, one state per row), for Monte Carlo, sampling-based planners
 * and learning code that would otherwise pay a Python call per state:
 *
 *   ah_frames_md          xi (9) -> T_W (4 frames x 4x4 row-major: {B}, {L1}, {L2}, hook), the
 *                         T_W of ah_kinematics without its CoMs and Jacobians (eq 3.18)
 *
 *   ah_aba_batch          xi (n, 9), nu (n, 8), u_B (n, 8)    -> nu_dot (n, 8)
 *   ah_rnea_batch         xi (n, 9), nu (n, 8), nu_dot (n, 8) -> u_B (n, 8)
 *   ah_mass_matrix_batch  xi (n, 9)                           -> M (n, 8, 8)
 *   ah_frames_batch       xi (n, 9)                           -> T_W (n, 4, 4, 4)
 *
 * Each row is the corresponding *_md call (ah_dynamics.h): the same kernel, vectorised
 * across rows where the host allows (AVX2 + FMA on x86-64), so a row may differ from
 * the single call by rounding (a few ulps), never more. A row that fails
 * (non-finite input, zero quaternion) leaves its output row untouched and the rest
 * are still computed; the return value is AH_OK, or the status of the first failing
 * row with its index in *bad_row (when bad_row is not NULL; -1 when all succeeded). */
#ifndef AH_DYN_BATCH_H
#define AH_DYN_BATCH_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_dynamics.h"

#ifdef __cplusplus
extern "C" {
#endif

int ah_frames_md(const ah_dyn_model_t *m, const double xi[9], double T_W[64]);

int ah_aba_batch(const ah_dyn_model_t *m, long n, const double *xi, const double *nu, const double *u_B,
                 double *nu_dot, long *bad_row);
int ah_rnea_batch(const ah_dyn_model_t *m, long n, const double *xi, const double *nu, const double *nu_dot,
                  double *u_B, long *bad_row);
int ah_mass_matrix_batch(const ah_dyn_model_t *m, long n, const double *xi, double *M, long *bad_row);
int ah_frames_batch(const ah_dyn_model_t *m, long n, const double *xi, double *T_W, long *bad_row);

/* The same batches for a caller that cuts one batch of n_all rows into parts (its
 * threads) and calls these on each part's n rows: a part's rows get the same bits as in
 * one call, and its output is stored as the whole batch's would be (streaming stores
 * when the whole output is too large for the cache), so parts cost what their rows
 * cost in one call. n_all below n is taken as n; the calls above are n_all = n. */
int ah_aba_batch_part(const ah_dyn_model_t *m, long n, long n_all, const double *xi, const double *nu,
                      const double *u_B, double *nu_dot, long *bad_row);
int ah_rnea_batch_part(const ah_dyn_model_t *m, long n, long n_all, const double *xi, const double *nu,
                       const double *nu_dot, double *u_B, long *bad_row);
int ah_mass_matrix_batch_part(const ah_dyn_model_t *m, long n, long n_all, const double *xi, double *M,
                              long *bad_row);
int ah_frames_batch_part(const ah_dyn_model_t *m, long n, long n_all, const double *xi, double *T_W, long *bad_row);

/* The batches' scalar reference: n single calls of fn (one of the AH_DYN_ROWS_*) in
 * one C loop, with the same arguments and failure rules as the batch of fn (b and c
 * unused by CRBA and frames). For tests and for benchmarks that need a single call's
 * C time without the binding's. */
#define AH_DYN_ROWS_ABA 0
#define AH_DYN_ROWS_RNEA 1
#define AH_DYN_ROWS_CRBA 2
#define AH_DYN_ROWS_FRAMES 3
int ah_dyn_rows(int fn, const ah_dyn_model_t *m, long n, const double *xi, const double *b, const double *c,
                double *out, long *bad_row);

#ifdef __cplusplus
}
#endif
#endif /* AH_DYN_BATCH_H */
