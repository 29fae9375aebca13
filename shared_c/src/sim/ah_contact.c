/* ah_contact.c — spring-damper ground contact with anchored (stick-slip) friction;
 * see ah_contact.h for the model. */
#include "aerohook/ah_contact.h"

#include "aerohook/ah_math.h"

#include <math.h>

int ah_contact_params_check(const ah_contact_params_t *cp)
{
    if (!cp) return AH_ERR_ARG;
    if (!isfinite(cp->stiffness) || !isfinite(cp->damping) || !isfinite(cp->mu) ||
        !isfinite(cp->tangent_stiffness) || !isfinite(cp->tangent_damping))
        return AH_ERR_NONFINITE;
    if (!(cp->stiffness > 0.0) || cp->damping < 0.0 || cp->mu < 0.0 || cp->tangent_stiffness < 0.0 ||
        cp->tangent_damping < 0.0)
        return AH_ERR_RANGE;
    return AH_OK;
}

void ah_contact_state_init(ah_contact_state_t *cs)
{
    cs->anchor_W[0] = cs->anchor_W[1] = cs->anchor_W[2] = 0.0;
    cs->active = 0;
    cs->sliding = 0;
}

double ah_contact_force(const ah_contact_params_t *cp, const ah_contact_state_t *cs, double ground_z,
                        const double p_W[3], const double v_W[3], double f_W[3])
{
    double depth = ground_z - p_W[2], fn, ft[2], nt, lim;
    int i;
    f_W[0] = f_W[1] = f_W[2] = 0.0;
    if (!(depth > 0.0)) return 0.0;
    fn = cp->stiffness * depth - cp->damping * v_W[2];
    if (!(fn > 0.0)) return 0.0; /* a point leaving faster than the spring relaxes: no pull */
    for (i = 0; i < 2; ++i) {
        ft[i] = -cp->tangent_damping * v_W[i];
        if (cs->active) ft[i] -= cp->tangent_stiffness * (p_W[i] - cs->anchor_W[i]);
    }
    nt = sqrt(ft[0] * ft[0] + ft[1] * ft[1]);
    lim = cp->mu * fn;
    if (nt > lim) { /* sliding: Coulomb force along the regularized direction */
        ft[0] *= lim / nt;
        ft[1] *= lim / nt;
    }
    f_W[0] = ft[0];
    f_W[1] = ft[1];
    f_W[2] = fn;
    return fn;
}

void ah_contact_update(const ah_contact_params_t *cp, ah_contact_state_t *cs, double ground_z,
                       const double p_W[3], const double v_W[3])
{
    double depth = ground_z - p_W[2], fn, d[2], nd, lim;
    cs->sliding = 0;
    fn = cp->stiffness * depth - cp->damping * v_W[2];
    if (!(depth > 0.0) || !(fn > 0.0)) {
        ah_contact_state_init(cs);
        return;
    }
    if (!cs->active) {
        cs->anchor_W[0] = p_W[0];
        cs->anchor_W[1] = p_W[1];
        cs->anchor_W[2] = ground_z;
        cs->active = 1;
        return;
    }
    if (!(cp->tangent_stiffness > 0.0)) { /* no sticking spring: the anchor is meaningless */
        cs->anchor_W[0] = p_W[0];
        cs->anchor_W[1] = p_W[1];
        return;
    }
    d[0] = p_W[0] - cs->anchor_W[0];
    d[1] = p_W[1] - cs->anchor_W[1];
    nd = sqrt(d[0] * d[0] + d[1] * d[1]);
    lim = cp->mu * (cp->stiffness * depth) / cp->tangent_stiffness; /* spring stretch at the cone */
    if (nd > lim) { /* slip: pull the anchor to the cone's edge, behind the point */
        cs->anchor_W[0] = p_W[0] - d[0] * (lim / nd);
        cs->anchor_W[1] = p_W[1] - d[1] * (lim / nd);
        cs->sliding = 1;
    }
}

double ah_contact_energy(const ah_contact_params_t *cp, const ah_contact_state_t *cs, double ground_z,
                         const double p_W[3])
{
    double depth = ground_z - p_W[2], e = 0.0, dx, dy;
    if (!(depth > 0.0)) return 0.0;
    e = 0.5 * cp->stiffness * depth * depth;
    if (cs->active) {
        dx = p_W[0] - cs->anchor_W[0];
        dy = p_W[1] - cs->anchor_W[1];
        e += 0.5 * cp->tangent_stiffness * (dx * dx + dy * dy);
    }
    return e;
}
