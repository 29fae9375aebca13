/* ah_test_vehicle.h — the default vehicle of SPEC section 4, written out by hand for
 * the C tests and benchmarks. It is deliberately independent of params.toml (and of
 * the header generated from it), so the C suites check the models against the
 * specification's numbers rather than against our own parameter plumbing. */
#ifndef AH_TEST_VEHICLE_H
#define AH_TEST_VEHICLE_H

#include "aerohook/ah_params.h"
#include "aerohook/ah_world.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Every field of *p set (unused ones zero) to the SPEC section 4 defaults. */
void ah_test_spec_vehicle(ah_vehicle_t *p);
/* One contact law's constants: normal stiffness/damping, friction, tangential spring/damper. */
void ah_test_contact(ah_contact_params_t *c, double k, double d, double mu, double kt, double dt_);
/* The world of the C world tests and benchmark: four feet 0.33 m below the CoM, the
 * pallet and its loop, turbulence length scales (engineering values, as params.toml). */
void ah_test_world_params(ah_world_params_t *wp);

#ifdef __cplusplus
}
#endif
#endif /* AH_TEST_VEHICLE_H */
