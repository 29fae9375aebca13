/* bench_world.c — cost of one world step (ah_world_step): the plant's RK4 with the
 * feet, hook and pallet contact and the wind evaluated at every stage, the anchor /
 * pallet / turbulence updates and the truth (one more right-hand side). Three cases:
 * standing on the four feet, standing on the resting pallet, and flying through
 * turbulence. */
#include "ah_bench.h"
#include "ah_test_vehicle.h"

#include "aerohook/ah_world.h"

#include <string.h>

#define REPS 7
#define STEPS 200

static double time_world(ah_world_t *w, const ah_plant_state_t *s0, const ah_plant_input_t *in,
                         volatile double *sink)
{
    static ah_world_truth_t tr;
    double t[REPS];
    int r, k;
    for (r = 0; r < REPS; ++r) {
        unsigned long long t0;
        if (ah_world_set_state(w, s0) != AH_OK) *sink += 1.0;
        t0 = ah_test_counter();
        for (k = 0; k < STEPS; ++k)
            if (ah_world_step(w, in, 1e-3, &tr) != AH_OK) *sink += 1.0;
        t[r] = (double)(ah_test_counter() - t0) / STEPS;
        *sink += tr.xi[2];
    }
    return ah_bench_median(t, REPS);
}

void ah_suite_world(void)
{
    static ah_vehicle_t p; /* static: large for a Cortex-M stack */
    static ah_world_params_t wp;
    static ah_world_t w;
    ah_plant_config_t cfg;
    ah_plant_input_t in;
    ah_plant_state_t s;
    double r0[3] = {0.0, 0.0, 0.33}, th[2] = {0.0, 0.0}, far[3] = {1.0, 0.0, 0.0};
    volatile double sink = 0.0;
    int i;
    ah_test_spec_vehicle(&p);
    ah_test_world_params(&wp);
    ah_plant_config_default(&cfg);
    memset(&in, 0, sizeof(in));
    if (ah_world_init(&w, &p, &cfg, &wp, 1u) != AH_OK) sink += 1.0;
    if (ah_world_set_pallet(&w, far, 0.0) != AH_OK) sink += 1.0; /* init puts it under the vehicle */
    ah_plant_state_init(&s, r0, th, 0.0);
    ah_bench_report("ah_world_step standing on 4 feet", time_world(&w, &s, &in, &sink), REPS, STEPS);
    /* the same on the resting pallet's top (ah_contact_box for the feet and the hook) */
    wp.pallet_size[0] = wp.pallet_size[1] = 0.45;
    if (ah_world_init(&w, &p, &cfg, &wp, 1u) != AH_OK) sink += 1.0;
    far[0] = 0.0;
    far[1] = 0.05; /* the hook beside the loop */
    if (ah_world_set_pallet(&w, far, 0.3) != AH_OK) sink += 1.0;
    r0[2] = 0.33 + wp.pallet_size[2];
    ah_plant_state_init(&s, r0, th, 0.0);
    ah_bench_report("ah_world_step standing on the pallet", time_world(&w, &s, &in, &sink), REPS, STEPS);
    ah_test_world_params(&wp);
    for (i = 0; i < 3; ++i) wp.turb_sigma[i] = 0.5;
    if (ah_world_init(&w, &p, &cfg, &wp, 1u) != AH_OK) sink += 1.0;
    r0[2] = 2.0;
    ah_plant_state_init(&s, r0, th, 600.0);
    for (i = 0; i < 4; ++i) in.throttle[i] = 51.0;
    ah_bench_report("ah_world_step flying, turbulence", time_world(&w, &s, &in, &sink), REPS, STEPS);
    (void)sink;
}
