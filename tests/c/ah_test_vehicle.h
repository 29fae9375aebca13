/* ah_test_vehicle.h — the default vehicle of SPEC section 4, written out by hand for
 * the C tests and benchmarks. It is deliberately independent of params.toml (and of
 * the header generated from it), so the C suites check the models against the
 * specification's numbers rather than against our own parameter plumbing. */
#ifndef AH_TEST_VEHICLE_H
#define AH_TEST_VEHICLE_H

#include "aerohook/ah_params.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Every field of *p set (unused ones zero) to the SPEC section 4 defaults. */
void ah_test_spec_vehicle(ah_vehicle_t *p);

#ifdef __cplusplus
}
#endif
#endif /* AH_TEST_VEHICLE_H */
