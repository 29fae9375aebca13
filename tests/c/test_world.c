/* test_world.c — ah_contact and ah_world on the host and the Cortex-M7: the contact
 * law's cases (no contact, static spring force, no pull while leaving, friction
 * limited to the cone, anchor slip), the vehicle resting on its legs (feet carry
 * exactly the weight, sag W / 4k, no drift), a seeded turbulence run replaying
 * bit for bit, and bad input refused with the world untouched. */
#include "ah_test.h"
#include "ah_test_vehicle.h"

#include "aerohook/ah_world.h"

#include <string.h>

static void test_contact_law(void)
{
    ah_contact_params_t c;
    ah_contact_state_t s;
    double p[3] = {0.0, 0.0, -0.002}, v[3] = {0.0, 0.0, 0.0}, f[3];
    ah_test_contact(&c, 5000.0, 80.0, 0.5, 2000.0, 40.0);
    AH_CHECK(ah_contact_params_check(&c) == AH_OK);
    ah_contact_state_init(&s);
    AH_CHECK_NEAR(ah_contact_force(&c, &s, 0.0, p, v, f), 10.0, 1e-12); /* k d */
    AH_CHECK_NEAR(f[2], 10.0, 1e-12);
    p[2] = 0.001; /* above the ground */
    AH_CHECK(ah_contact_force(&c, &s, 0.0, p, v, f) == 0.0 && f[2] == 0.0);
    p[2] = -0.002;
    v[2] = 1.0; /* leaving faster than the spring relaxes: the ground never pulls */
    AH_CHECK(ah_contact_force(&c, &s, 0.0, p, v, f) == 0.0 && f[0] == 0.0 && f[2] == 0.0);
    v[2] = 0.0;
    v[0] = 2.0; /* sliding: the tangential force is mu f_n against the motion */
    ah_contact_force(&c, &s, 0.0, p, v, f);
    AH_CHECK_NEAR(f[0], -0.5 * 10.0, 1e-12);
    v[0] = 0.0;
    ah_contact_update(&c, &s, 0.0, p, v); /* touchdown: anchored here */
    AH_CHECK(s.active && s.anchor_W[0] == 0.0);
    p[0] = 0.001; /* inside the cone: spring force, anchor stays */
    ah_contact_force(&c, &s, 0.0, p, v, f);
    AH_CHECK_NEAR(f[0], -2.0, 1e-12);
    ah_contact_update(&c, &s, 0.0, p, v);
    AH_CHECK(!s.sliding && s.anchor_W[0] == 0.0);
    p[0] = 0.01; /* beyond: the anchor slips to the cone's edge, mu k d / k_t behind */
    ah_contact_update(&c, &s, 0.0, p, v);
    AH_CHECK(s.sliding);
    AH_CHECK_NEAR(s.anchor_W[0], 0.01 - 0.5 * 10.0 / 2000.0, 1e-15);
    p[2] = 0.01;
    ah_contact_update(&c, &s, 0.0, p, v); /* lift-off forgets the anchor */
    AH_CHECK(!s.active);
    c.stiffness = -1.0;
    AH_CHECK(ah_contact_params_check(&c) == AH_ERR_RANGE);
    c.stiffness = NAN;
    AH_CHECK(ah_contact_params_check(&c) == AH_ERR_NONFINITE);
}

static int same_world(const ah_world_t *a, const ah_world_t *b)
{
    int i;
    for (i = 0; i < AH_NQ; ++i) if (a->plant.xi[i] != b->plant.xi[i]) return 0;
    for (i = 0; i < AH_NV; ++i) if (a->plant.nu[i] != b->plant.nu[i]) return 0;
    for (i = 0; i < 3; ++i) if (a->turb_W[i] != b->turb_W[i]) return 0;
    return a->plant.t == b->plant.t;
}

void ah_suite_world(void)
{
    static ah_vehicle_t p;
    static ah_world_params_t wp;
    static ah_world_t w, w2;
    static ah_world_truth_t tr;
    ah_plant_config_t cfg;
    ah_plant_input_t in;
    ah_plant_state_t s;
    double r0[3] = {0.0, 0.0, 0.33}, th[2] = {0.0, 0.0}, total = 0.0, wgt, fz = 0.0;
    int i;

    test_contact_law();

    ah_test_spec_vehicle(&p);
    ah_test_world_params(&wp);
    ah_plant_config_default(&cfg);
    memset(&in, 0, sizeof(in));
    AH_CHECK(ah_world_init(&w, &p, &cfg, &wp, 1u) == AH_OK);
    ah_plant_state_init(&s, r0, th, 0.0); /* feet just touching */
    AH_CHECK(ah_world_set_state(&w, &s) == AH_OK);
    AH_CHECK(ah_world_run(&w, &in, 1e-3, 2000, &tr) == AH_OK);
    for (i = 0; i < 3; ++i) total += p.bodies[i].mass;
    wgt = total * p.gravity;
    for (i = 0; i < AH_WORLD_NFEET; ++i) {
        AH_CHECK(tr.foot_contact[i]);
        fz += tr.foot_force_W[3 * i + 2];
    }
    AH_CHECK_NEAR(fz, wgt, 1e-9 * wgt);
    AH_CHECK_NEAR(tr.xi[2], 0.33 - wgt / (4.0 * 5000.0), 1e-9); /* static sag of four springs */
    AH_CHECK_NEAR(tr.xi[0], 0.0, 1e-12);
    AH_CHECK_NEAR(tr.specific_force_B[2], p.gravity, 1e-9);
    AH_CHECK(!tr.hook_contact && !tr.pallet_carried);

    /* bad input: refused, the world untouched */
    w2 = w;
    in.throttle[1] = NAN;
    AH_CHECK(ah_world_step(&w, &in, 1e-3, &tr) == AH_ERR_NONFINITE);
    in.throttle[1] = 120.0;
    AH_CHECK(ah_world_step(&w, &in, 1e-3, &tr) == AH_ERR_RANGE);
    in.throttle[1] = 0.0;
    AH_CHECK(ah_world_step(&w, &in, 0.0, &tr) == AH_ERR_RANGE);
    AH_CHECK(same_world(&w, &w2));
    AH_CHECK(ah_world_set_pallet(&w, r0, NAN) == AH_ERR_NONFINITE);
    wp.gear.mu = -0.1;
    AH_CHECK(ah_world_init(&w2, &p, &cfg, &wp, 1u) == AH_ERR_RANGE);
    wp.gear.mu = 0.6;
    wp.pallet_pendulum = 1; /* a pendulum needs a rope with stiffness */
    AH_CHECK(ah_world_init(&w2, &p, &cfg, &wp, 1u) == AH_ERR_RANGE);
    wp.rope_stiffness = 2000.0;
    wp.rope_damping = 5.0;
    AH_CHECK(ah_world_init(&w2, &p, &cfg, &wp, 1u) == AH_OK);
    wp.pallet_pendulum = 0;

    /* turbulence: a seed replays bit for bit, another seed differs */
    for (i = 0; i < 3; ++i) wp.turb_sigma[i] = 0.5;
    for (i = 0; i < 4; ++i) in.throttle[i] = 55.0;
    AH_CHECK(ah_world_init(&w, &p, &cfg, &wp, 42u) == AH_OK);
    AH_CHECK(ah_world_init(&w2, &p, &cfg, &wp, 42u) == AH_OK);
    AH_CHECK(ah_world_set_state(&w, &s) == AH_OK && ah_world_set_state(&w2, &s) == AH_OK);
    AH_CHECK(ah_world_run(&w, &in, 1e-3, 500, NULL) == AH_OK);
    AH_CHECK(ah_world_run(&w2, &in, 1e-3, 500, NULL) == AH_OK);
    AH_CHECK(same_world(&w, &w2));
    AH_CHECK(ah_world_init(&w2, &p, &cfg, &wp, 43u) == AH_OK);
    AH_CHECK(ah_world_set_state(&w2, &s) == AH_OK);
    AH_CHECK(ah_world_run(&w2, &in, 1e-3, 500, NULL) == AH_OK);
    AH_CHECK(!same_world(&w, &w2));
}
