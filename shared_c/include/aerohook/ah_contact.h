/* ah_contact.h — compliant point contact with the flat ground z = ground_z ({W}, ENU).
 *
 * Normal: a spring-damper on the penetration depth d = ground_z - p_z,
 *   f_n = max(0, k d - c v_z)  for d > 0, else 0,
 * clipped at zero so the ground never pulls (no sticky take-off).
 * Tangential: regularized Coulomb friction with a sticking regime (a "bristle" /
 * anchor model): while in contact the point is tied to an anchor on the ground by
 * a tangential spring-damper, f_t = -k_t (p_t - a_t) - c_t v_t, limited to
 * |f_t| <= mu f_n. The anchor is fixed over one integration step (so the force is
 * a smooth function of the state inside the RK4 stages) and is moved afterwards by
 * ah_contact_update: it follows the point when the spring alone exceeds the
 * friction cone (sliding), and stays put otherwise (sticking: zero drift under
 * forces inside the cone, unlike a pure viscous regularization). A point touching
 * down inside a step has no anchor yet: it sees only the damping term.
 *
 * State per point lives in ah_contact_state_t (no hidden state). */
#ifndef AH_CONTACT_H
#define AH_CONTACT_H

#include "aerohook/ah_common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double stiffness;         /* normal spring k [N/m] */
    double damping;           /* normal damper c [N s/m] */
    double mu;                /* Coulomb friction coefficient [-] */
    double tangent_stiffness; /* sticking spring k_t [N/m] */
    double tangent_damping;   /* sticking damper c_t [N s/m] */
} ah_contact_params_t;

typedef struct {
    double anchor_W[3]; /* stick anchor on the ground (z = ground_z) [m] */
    int active;         /* 1: in contact at the end of the last step (anchor valid) */
    int sliding;        /* 1: the last update moved the anchor (friction cone reached) */
} ah_contact_state_t;

/* AH_OK, or AH_ERR_NONFINITE / AH_ERR_RANGE (negative coefficients). */
int ah_contact_params_check(const ah_contact_params_t *cp);

/* A point out of contact (no anchor). */
void ah_contact_state_init(ah_contact_state_t *cs);

/* Force of the ground on a point at p_W moving at v_W (world frame). Returns the
 * normal force f_n >= 0 (0: no contact) and fills f_W. Inputs must be finite. */
double ah_contact_force(const ah_contact_params_t *cp, const ah_contact_state_t *cs, double ground_z,
                        const double p_W[3], const double v_W[3], double f_W[3]);

/* After a step: (re)anchor a point that touched down, release one that left the
 * ground, and drag the anchor along when the spring force exceeds mu f_n. */
void ah_contact_update(const ah_contact_params_t *cp, ah_contact_state_t *cs, double ground_z,
                       const double p_W[3], const double v_W[3]);

/* Elastic energy stored in the contact springs (normal and sticking) [J]. */
double ah_contact_energy(const ah_contact_params_t *cp, const ah_contact_state_t *cs, double ground_z,
                         const double p_W[3]);

#ifdef __cplusplus
}
#endif
#endif /* AH_CONTACT_H */
