/* ah_timing.c — benchmark call loops of ah_timing.h. */
#include "aerohook/ah_timing.h"

/* The loop every ah_repeat_* runs: the arguments checked, CALL n times (stopping at the
 * first error), the checksum the sum of out[0] so the calls cannot be optimised away. */
#define AH_REPEAT(OBJ, CALL)                                                  \
    do {                                                                      \
        long k;                                                               \
        double sum = 0.0;                                                     \
        if (!fn || !(OBJ) || !out || !checksum || n < 1) return AH_ERR_ARG;   \
        for (k = 0; k < n; ++k) {                                             \
            int st = (CALL);                                                  \
            if (st < 0) return st;                                            \
            sum += out[0];                                                    \
        }                                                                     \
        *checksum = sum;                                                      \
        return AH_OK;                                                         \
    } while (0)

int ah_repeat_dyn(ah_dyn_fn_t fn, const ah_vehicle_t *p, const double *a, const double *b, const double *c,
                  double *out, long n, double *checksum)
{
    AH_REPEAT(p, fn(p, a, b, c, out));
}

int ah_repeat_dyn_md(ah_dyn_md_fn_t fn, const ah_dyn_model_t *m, const double *a, const double *b,
                     const double *c, double *out, long n, double *checksum)
{
    AH_REPEAT(m, fn(m, a, b, c, out));
}

int ah_repeat_dyn_v(ah_dyn_v_fn_t fn, const ah_vehicle_t *p, double v, const double *a, const double *b,
                    const double *c, double *out, long n, double *checksum)
{
    AH_REPEAT(p, fn(p, v, a, b, c, out));
}
