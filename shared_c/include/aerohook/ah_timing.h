/* ah_timing.h — call loops for benchmarks run from the host (aerohook.bench).
 *
 * Timing is the caller's job (shared_c has no clock): Python times one call of
 * these loops and divides by n, so the per-call figure carries no Python or cffi
 * overhead. The dynamics entry points of shared_c share a few shapes, so a loop
 * per shape times any of them through a function pointer:
 *   ah_dyn_fn_t     int f(vehicle, a, b, c, out)        ah_aba, ah_rnea
 *   ah_dyn_md_fn_t  int f(model, a, b, c, out)          ah_aba_md, ah_rnea_md
 *   ah_dyn_v_fn_t   int f(vehicle, v, a, b, c, out)     ah_lagrange_fd, ah_lagrange_id */
#ifndef AH_TIMING_H
#define AH_TIMING_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_params.h"
#include "aerohook/ah_dynamics.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef int (*ah_dyn_fn_t)(const ah_vehicle_t *p, const double *a, const double *b, const double *c, double *out);
typedef int (*ah_dyn_md_fn_t)(const ah_dyn_model_t *m, const double *a, const double *b, const double *c,
                              double *out);
typedef int (*ah_dyn_v_fn_t)(const ah_vehicle_t *p, double v, const double *a, const double *b, const double *c,
                             double *out);

/* Call fn n times (n >= 1) with the same arguments; out[0] of every call is summed
 * into *checksum so the calls cannot be elided. Returns AH_OK or the first failure. */
int ah_repeat_dyn(ah_dyn_fn_t fn, const ah_vehicle_t *p, const double *a, const double *b, const double *c,
                  double *out, long n, double *checksum);
int ah_repeat_dyn_md(ah_dyn_md_fn_t fn, const ah_dyn_model_t *m, const double *a, const double *b,
                     const double *c, double *out, long n, double *checksum);
int ah_repeat_dyn_v(ah_dyn_v_fn_t fn, const ah_vehicle_t *p, double v, const double *a, const double *b,
                    const double *c, double *out, long n, double *checksum);

#ifdef __cplusplus
}
#endif
#endif /* AH_TIMING_H */
