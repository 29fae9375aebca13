/* ah_est_encoders.c — joint encoder measurement model, eq 3.91: the Dynamixel
 * reports joint angles and joint rates, z = [theta, theta_dot] + noise (eq 5.37's
 * last two blocks). The model is linear in the error state, so the unscented
 * update reduces exactly to the Kalman update done by ah_est_linear_update. */
#include "ah_est_internal.h"

#include <math.h>

#include "aerohook/ah_math.h"

int ah_est_update_encoders(ah_est_t *e, const ah_est_params_t *p, const double theta[2], const double theta_dot[2])
{
    static const int idx[4] = {AH_EST_TH, AH_EST_TH + 1, AH_EST_THD, AH_EST_THD + 1};
    double z[4], r[4];
    int i;
    if (!e || !p || !theta || !theta_dot) return AH_ERR_ARG;
    if (!ah_all_finite(theta, 2) || !ah_all_finite(theta_dot, 2))
        return ah_est_reject_input(e, AH_EST_ENCODERS, AH_ERR_NONFINITE);
    for (i = 0; i < 2; ++i)
        if (theta[i] < p->joint_lo[i] || theta[i] > p->joint_hi[i] || fabs(theta_dot[i]) > p->joint_rate_max)
            return ah_est_reject_input(e, AH_EST_ENCODERS, AH_ERR_RANGE);
    for (i = 0; i < 2; ++i) {
        z[i] = theta[i];
        z[2 + i] = theta_dot[i];
        r[i] = p->enc_theta_sigma * p->enc_theta_sigma;
        r[2 + i] = p->enc_rate_sigma * p->enc_rate_sigma;
    }
    return ah_est_linear_update(e, p, 4, idx, z, r, p->gate_encoders, AH_EST_ENCODERS);
}
