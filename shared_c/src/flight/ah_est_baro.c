/* ah_est_baro.c — barometric altitude (the barometer the thesis suggests in ch. 7).
 *
 * Choice: a reference reset, not a bias state (the error state stays the 19 of
 * eq 5.35). The datum baro_ref = alt - p_z is fixed after ah_est_init or
 * ah_est_baro_reset once the height is known (sqrt(P_zz) <= baro_ref_sigma): a
 * datum taken from an uncertain height would carry that error
 * into every later sample while the filter believed it, and lock the camera out
 * by its gate. One sample is 0.1 m noisy, so the datum is the mean of
 * baro_ref_samples of them. Afterwards z = alt - baro_ref measures p_z. Slow
 * pressure drift is absorbed in baro_sigma; the caller re-references (e.g. on the
 * ground, or while the camera holds the height) with ah_est_baro_reset. */
#include "ah_est_internal.h"

#include <math.h>

int ah_est_update_baro(ah_est_t *e, const ah_est_params_t *p, double alt)
{
    static const int idx[1] = {AH_EST_POS + 2};
    double z, r;
    if (!e || !p) return AH_ERR_ARG;
    if (!isfinite(alt)) return ah_est_reject_input(e, AH_EST_BARO, AH_ERR_NONFINITE);
    if (fabs(alt) > p->alt_max) return ah_est_reject_input(e, AH_EST_BARO, AH_ERR_RANGE);
    if (!e->baro_ref_set) {
        int iz = (AH_EST_POS + 2) * (AH_EST_N + 1);
        if (!(e->P[iz] <= p->baro_ref_sigma * p->baro_ref_sigma)) return AH_EST_DEFERRED;
        /* running mean of alt - p_z */
        e->baro_ref_count++;
        e->baro_ref += (alt - e->x[AH_EST_POS + 2] - e->baro_ref) / e->baro_ref_count;
        if (e->baro_ref_count >= p->baro_ref_samples) e->baro_ref_set = 1;
        return AH_EST_DEFERRED;
    }
    z = alt - e->baro_ref;
    r = p->baro_sigma * p->baro_sigma;
    return ah_est_linear_update(e, p, 1, idx, &z, &r, p->gate_baro, AH_EST_BARO);
}

void ah_est_baro_reset(ah_est_t *e)
{
    if (!e) return;
    e->baro_ref_set = 0;
    e->baro_ref_count = 0;
    e->baro_ref = 0.0;
}
