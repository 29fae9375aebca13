/* ah_timing.c — benchmark call loops of ah_timing.h. */
#include "aerohook/ah_timing.h"

int ah_repeat_dyn(ah_dyn_fn_t fn, const ah_vehicle_t *p, const double *a, const double *b, const double *c,
                  double *out, long n, double *checksum)
{
    long k;
    double sum = 0.0;
    if (!fn || !p || !out || !checksum || n < 1) return AH_ERR_ARG;
    for (k = 0; k < n; ++k) {
        int st = fn(p, a, b, c, out);
        if (st < 0) return st;
        sum += out[0];
    }
    *checksum = sum;
    return AH_OK;
}

int ah_repeat_dyn_md(ah_dyn_md_fn_t fn, const ah_dyn_model_t *m, const double *a, const double *b,
                     const double *c, double *out, long n, double *checksum)
{
    long k;
    double sum = 0.0;
    if (!fn || !m || !out || !checksum || n < 1) return AH_ERR_ARG;
    for (k = 0; k < n; ++k) {
        int st = fn(m, a, b, c, out);
        if (st < 0) return st;
        sum += out[0];
    }
    *checksum = sum;
    return AH_OK;
}

int ah_repeat_dyn_v(ah_dyn_v_fn_t fn, const ah_vehicle_t *p, double v, const double *a, const double *b,
                    const double *c, double *out, long n, double *checksum)
{
    long k;
    double sum = 0.0;
    if (!fn || !p || !out || !checksum || n < 1) return AH_ERR_ARG;
    for (k = 0; k < n; ++k) {
        int st = fn(p, v, a, b, c, out);
        if (st < 0) return st;
        sum += out[0];
    }
    *checksum = sum;
    return AH_OK;
}
