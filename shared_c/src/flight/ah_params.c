/* ah_params.c — sanity checks on a filled ah_vehicle_t. */
#include "aerohook/ah_params.h"

#include "aerohook/ah_math.h"

double ah_vehicle_total_mass(const ah_vehicle_t *p)
{
    int i;
    double m = 0.0;
    for (i = 0; i < AH_NUM_BODIES; ++i) m += p->bodies[i].mass;
    return m;
}

int ah_vehicle_check(const ah_vehicle_t *p)
{
    int i;
    if (!p) return AH_ERR_ARG;
    if (!ah_all_finite((const double *)p, (int)(sizeof(*p) / sizeof(double)))) return AH_ERR_NONFINITE;
    if (!(p->gravity > 0.0) || !(p->k_r > 0.0) || !(p->k_t > 0.0) || !(p->k_tau > 0.0)) return AH_ERR_RANGE;
    if (p->rotor_lag < 0.0 || !(p->servo_km > 0.0) || !(p->encoder_counts >= 1.0)) return AH_ERR_RANGE;
    for (i = 0; i < AH_NUM_BODIES; ++i) {
        double l[9];
        int j;
        if (!(p->bodies[i].mass > 0.0)) return AH_ERR_RANGE;
        for (j = 0; j < 9; ++j) l[j] = p->bodies[i].inertia[j];
        if (l[1] != l[3] || l[2] != l[6] || l[5] != l[7]) return AH_ERR_RANGE;
        if (ah_chol(l, 3) != AH_OK) return AH_ERR_RANGE;
    }
    for (i = 0; i < AH_NUM_JOINTS; ++i)
        if (!(p->joint_min[i] < p->joint_max[i])) return AH_ERR_RANGE;
    return AH_OK;
}
