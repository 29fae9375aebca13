/* test_world.c — ah_contact and ah_world on the host and the Cortex-M7: the contact
 * law's cases (no contact, static spring force, no pull while leaving, friction
 * limited to the cone, anchor slip), the vehicle resting on its legs (feet carry
 * exactly the weight, sag W / 4k, no drift), a seeded turbulence run replaying
 * bit for bit, and bad input refused with the world untouched. The resting pallet
 * as an obstacle (ah_contact_box): the face law on a turned box, the vehicle
 * standing on the pallet's top (sag W / 4k_body, the body carries the weight), a
 * foot pushed into a side pushed out along that side's normal, the hook dropped on
 * the top resting on it (depth f_n / k_hook), and a drop onto the top never creating
 * energy (kinetic from the mass matrix + gravity + contact springs). */
#include "ah_test.h"
#include "ah_test_vehicle.h"

#include "aerohook/ah_world.h"

#include "aerohook/ah_kinematics.h"
#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

#include <math.h>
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

static void test_box_contact_law(void)
{
    ah_contact_params_t c;
    ah_contact_box_t b;
    ah_contact_box_state_t s;
    const double yaw = 0.4, cy = cos(0.4), sy = sin(0.4);
    double ctr[3] = {1.0, -0.5, 0.0}, size[3] = {0.2, 0.15, 0.08}, p[3], v[3] = {0.0, 0.0, 0.0}, f[3];
    ah_test_contact(&c, 5000.0, 80.0, 0.5, 2000.0, 40.0);
    AH_CHECK(ah_contact_box_set(&b, ctr, yaw, size) == AH_OK);
    ah_contact_box_state_init(&s);
    /* 2 mm below the top, anywhere over it: straight up, k d */
    p[0] = ctr[0] + 0.05 * cy - 0.03 * sy;
    p[1] = ctr[1] + 0.05 * sy + 0.03 * cy;
    p[2] = 0.078;
    AH_CHECK_NEAR(ah_contact_box_force(&c, &s, &b, p, v, f), 10.0, 1e-9);
    AH_CHECK_NEAR(f[0], 0.0, 1e-12);
    AH_CHECK_NEAR(f[1], 0.0, 1e-12);
    AH_CHECK_NEAR(f[2], 10.0, 1e-9);
    AH_CHECK_NEAR(ah_contact_box_energy(&c, &s, &b, p), 0.5 * 5000.0 * 0.002 * 0.002, 1e-12);
    /* 3 mm inside the +y_P side at mid height: out along +y_P = (-sin, cos, 0) */
    p[0] = ctr[0] + 0.02 * cy - 0.072 * sy;
    p[1] = ctr[1] + 0.02 * sy + 0.072 * cy;
    p[2] = 0.04;
    AH_CHECK_NEAR(ah_contact_box_force(&c, &s, &b, p, v, f), 15.0, 1e-9);
    AH_CHECK_NEAR(f[0], -15.0 * sy, 1e-9);
    AH_CHECK_NEAR(f[1], 15.0 * cy, 1e-9);
    AH_CHECK_NEAR(f[2], 0.0, 1e-12);
    /* moving out of the side faster than the spring relaxes: no pull */
    v[0] = -sy;
    v[1] = cy;
    AH_CHECK(ah_contact_box_force(&c, &s, &b, p, v, f) == 0.0 && f[0] == 0.0 && f[1] == 0.0);
    v[0] = v[1] = 0.0;
    /* outside (beyond the side, above the top, under the ground): nothing */
    p[0] = ctr[0] - 0.08 * sy;
    p[1] = ctr[1] + 0.08 * cy;
    AH_CHECK(ah_contact_box_force(&c, &s, &b, p, v, f) == 0.0);
    p[0] = ctr[0];
    p[1] = ctr[1];
    p[2] = 0.081;
    AH_CHECK(ah_contact_box_force(&c, &s, &b, p, v, f) == 0.0);
    p[2] = -0.01;
    AH_CHECK(ah_contact_box_force(&c, &s, &b, p, v, f) == 0.0);
    /* a point landing 1 mm inside the +x_P edge anchors on the top and keeps it while it
     * sinks deeper than its distance to the side (no flip to a sideways push) */
    p[0] = ctr[0] + 0.099 * cy;
    p[1] = ctr[1] + 0.099 * sy;
    p[2] = 0.0795;
    ah_contact_box_update(&c, &s, &b, p, v);
    AH_CHECK(s.face == AH_BOX_FACE_TOP && s.face_state.active);
    p[2] = 0.078;
    ah_contact_box_force(&c, &s, &b, p, v, f);
    AH_CHECK_NEAR(f[2], 10.0, 1e-9);
    AH_CHECK_NEAR(f[0], 0.0, 1e-12);
    /* a fresh point at the same place chooses the side: the shallower face */
    ah_contact_box_state_init(&s);
    ah_contact_box_force(&c, &s, &b, p, v, f);
    AH_CHECK_NEAR(f[0], 5.0 * cy, 1e-9);
    AH_CHECK_NEAR(f[2], 0.0, 1e-12);
    /* sticking on the top: a tangential shift inside the cone pulls back by k_t dx */
    p[0] = ctr[0];
    p[1] = ctr[1];
    p[2] = 0.078;
    ah_contact_box_update(&c, &s, &b, p, v);
    AH_CHECK(s.face == AH_BOX_FACE_TOP);
    p[0] += 0.001 * cy; /* 1 mm along x_P */
    p[1] += 0.001 * sy;
    ah_contact_box_force(&c, &s, &b, p, v, f);
    AH_CHECK_NEAR(f[0], -2.0 * cy, 1e-9);
    AH_CHECK_NEAR(f[1], -2.0 * sy, 1e-9);
    p[2] = 0.09; /* left: state forgotten */
    ah_contact_box_update(&c, &s, &b, p, v);
    AH_CHECK(s.face == AH_BOX_FACE_NONE && !s.face_state.active);
    size[1] = 0.0;
    AH_CHECK(ah_contact_box_set(&b, ctr, yaw, size) == AH_ERR_RANGE);
    size[1] = 0.15;
    AH_CHECK(ah_contact_box_set(&b, ctr, NAN, size) == AH_ERR_NONFINITE);
}

/* Kinetic (mass matrix) + gravitational energy of the vehicle + the feet's and the
 * hook's contact springs against the ground and the resting pallet. */
static double world_energy(const ah_world_t *w, const ah_world_truth_t *tr)
{
    static double M[64];
    ah_kin_t k;
    double e = 0.0, R[9], q[4], foot[3];
    int i, j;
    if (ah_mass_matrix(&w->vehicle, w->plant.xi, M) != AH_OK || ah_kinematics(&w->vehicle, w->plant.xi, &k) != AH_OK)
        return NAN;
    for (i = 0; i < AH_NV; ++i)
        for (j = 0; j < AH_NV; ++j) e += 0.5 * w->plant.nu[i] * M[AH_NV * i + j] * w->plant.nu[j];
    for (i = 0; i < 3; ++i) e += w->vehicle.gravity * w->vehicle.bodies[i].mass * k.com_W[3 * i + 2];
    for (i = 0; i < 4; ++i) q[i] = w->plant.xi[3 + i];
    ah_quat_to_mat(q, R);
    for (i = 0; i < AH_WORLD_NFEET; ++i) {
        ah_m3_mulv(R, w->wp.feet_B + 3 * i, foot);
        for (j = 0; j < 3; ++j) foot[j] += w->plant.xi[j];
        e += ah_contact_energy(&w->wp.gear, &w->feet[i], w->wp.ground_z, foot);
        e += ah_contact_box_energy(&w->wp.pallet_body, &w->pallet_feet[i], &w->pallet_box, foot);
    }
    e += ah_contact_energy(&w->wp.hook, &w->hook, w->wp.ground_z, tr->hook_W);
    e += ah_contact_box_energy(&w->wp.hook, &w->pallet_hook, &w->pallet_box, tr->hook_W);
    return e;
}

/* The resting pallet as an obstacle for the feet and the hook. */
static void test_pallet_obstacle(const ah_vehicle_t *p)
{
    static ah_world_params_t wp;
    static ah_world_t w;
    static ah_world_truth_t tr;
    ah_plant_config_t cfg;
    ah_plant_input_t in;
    ah_plant_state_t s;
    ah_kin_t k;
    const double top = 0.08, kb = 5000.0;
    double r0[3] = {0.0, 0.0, 0.0}, th[2] = {0.0, 0.0}, pos[3] = {0.0, 0.0, 0.0}, wgt = 0.0, e0, e, e_prev;
    double xi0[9] = {0, 0, 0, 1, 0, 0, 0, 0, 0.5}, fz = 0.0, min_hook = 1.0, c4 = cos(0.4), s4 = sin(0.4);
    int i, grew = 0;
    for (i = 0; i < 3; ++i) wgt += p->bodies[i].mass * p->gravity;
    ah_test_world_params(&wp);
    ah_plant_config_default(&cfg);
    memset(&in, 0, sizeof(in));

    /* standing on a pallet large enough for the four feet (turned 0.3 rad): at rest
     * on its top, sunk by W / (4 k_body), the body carrying the whole weight. The pallet
     * is 5 cm off centre: the hanging hook, 25 mm above the top, stays out of the loop's
     * capture volume (a bounce there would catch the pallet) */
    wp.pallet_size[0] = wp.pallet_size[1] = 0.45;
    AH_CHECK(ah_world_init(&w, p, &cfg, &wp, 1u) == AH_OK);
    pos[0] = 0.02;
    pos[1] = 0.05;
    AH_CHECK(ah_world_set_pallet(&w, pos, 0.3) == AH_OK);
    r0[2] = top + 0.33; /* feet just touching the top */
    ah_plant_state_init(&s, r0, th, 0.0);
    AH_CHECK(ah_world_set_state(&w, &s) == AH_OK);
    AH_CHECK(ah_world_run(&w, &in, 1e-3, 2000, &tr) == AH_OK);
    AH_CHECK(tr.pallet_contact == 15); /* four feet, not the hook (25 mm above the top) */
    AH_CHECK_NEAR(tr.xi[2] - 0.33, top - wgt / (4.0 * kb), 1e-6);
    AH_CHECK_NEAR(tr.pallet_body_force_W[2], wgt, 1e-6 * wgt);
    AH_CHECK_NEAR(tr.pallet_body_force_W[0], 0.0, 1e-9);
    for (i = 0; i < AH_WORLD_NFEET; ++i) AH_CHECK(!tr.foot_contact[i]); /* nothing on the ground */
    AH_CHECK_NEAR(tr.xi[0], 0.0, 1e-9);
    AH_CHECK(!tr.pallet_carried && tr.pallet_pos_W[0] == 0.02 && tr.pallet_yaw == 0.3); /* it stays put */
    AH_CHECK(w.n_catches == 0);

    /* foot 0 3 mm inside the -x_P side of a turned pallet, at mid height, the weight held
     * by an external lift: pushed out along -x_P, horizontally, and away */
    ah_test_world_params(&wp);
    AH_CHECK(ah_world_init(&w, p, &cfg, &wp, 1u) == AH_OK);
    pos[0] = 0.12 + 0.097 * c4; /* foot 0 at (0.12, -0.12): x_P = -0.097, y_P = 0 */
    pos[1] = -0.12 + 0.097 * s4;
    AH_CHECK(ah_world_set_pallet(&w, pos, 0.4) == AH_OK);
    r0[2] = 0.33 + 0.04;
    ah_plant_state_init(&s, r0, th, 0.0);
    AH_CHECK(ah_world_set_state(&w, &s) == AH_OK);
    in.f_ext_W[2] = wgt;
    AH_CHECK(ah_world_truth(&w, &in, &tr) == AH_OK);
    AH_CHECK(tr.pallet_contact == 1);
    AH_CHECK_NEAR(tr.pallet_body_force_W[0], -kb * 0.003 * c4, 1e-9);
    AH_CHECK_NEAR(tr.pallet_body_force_W[1], -kb * 0.003 * s4, 1e-9);
    AH_CHECK_NEAR(tr.pallet_body_force_W[2], 0.0, 1e-12);
    AH_CHECK(ah_world_run(&w, &in, 1e-3, 200, &tr) == AH_OK);
    AH_CHECK(tr.pallet_contact == 0);
    AH_CHECK(tr.nu[0] * c4 + tr.nu[1] * s4 < -0.01); /* moving away along -x_P */
    {
        double q[4], R[9], f0[3], dx, dy;
        for (i = 0; i < 4; ++i) q[i] = tr.xi[3 + i];
        ah_quat_to_mat(q, R);
        ah_m3_mulv(R, wp.feet_B, f0);
        dx = tr.xi[0] + f0[0] - pos[0];
        dy = tr.xi[1] + f0[1] - pos[1];
        AH_CHECK(c4 * dx + s4 * dy < -0.5 * wp.pallet_size[0]); /* outside the side now */
    }
    in.f_ext_W[2] = 0.0;

    /* the hook (arm tilted 0.5 rad, hook 9.6 cm behind the base) dropped from 2 cm onto a
     * small pallet under it (hook at x_P = 1 cm, y_P = 3 cm: beside the loop), the feet
     * beside it on the ground: it rests on the top, sunk by f_n / k_hook */
    ah_test_world_params(&wp);
    wp.pallet_size[0] = wp.pallet_size[1] = 0.1;
    wp.pallet_size[2] = 0.06;
    AH_CHECK(ah_kinematics(p, xi0, &k) == AH_OK);
    AH_CHECK(ah_world_init(&w, p, &cfg, &wp, 1u) == AH_OK);
    pos[0] = k.hook_W[0] - 0.01;
    pos[1] = k.hook_W[1] - 0.03;
    AH_CHECK(ah_world_set_pallet(&w, pos, 0.0) == AH_OK);
    r0[2] = 0.06 + 0.02 - k.hook_W[2];
    th[1] = 0.5;
    ah_plant_state_init(&s, r0, th, 0.0);
    AH_CHECK(ah_world_set_state(&w, &s) == AH_OK);
    for (i = 0; i < 3000; ++i) {
        AH_CHECK(ah_world_step(&w, &in, 1e-3, &tr) == AH_OK);
        if (tr.hook_W[2] < min_hook) min_hook = tr.hook_W[2];
    }
    AH_CHECK(tr.pallet_contact == AH_WORLD_PALLET_CONTACT_HOOK);
    for (i = 0; i < AH_WORLD_NFEET; ++i) AH_CHECK(tr.foot_contact[i]);
    fz = tr.pallet_body_force_W[2];
    AH_CHECK(fz > 0.01);
    AH_CHECK_NEAR(tr.hook_W[2], 0.06 - fz / wp.hook.stiffness, 1e-6); /* at rest on its spring */
    AH_CHECK(min_hook > 0.06 - 0.01); /* never went through the top (~6 mm at the impact on the soft hook spring) */
    AH_CHECK(fabs(tr.hook_W[0] - pos[0]) < 0.05 && fabs(tr.hook_W[1] - pos[1]) < 0.05 && w.n_catches == 0);
    th[1] = 0.0;

    /* a level drop of 5 cm onto a large pallet, only the contact dissipating: the energy
     * never grows and most of it is gone */
    ah_test_world_params(&wp);
    wp.pallet_size[0] = wp.pallet_size[1] = 0.45;
    cfg.rotor_forces = 0;
    cfg.drag = 0;
    cfg.joint_friction = 0;
    AH_CHECK(ah_world_init(&w, p, &cfg, &wp, 1u) == AH_OK);
    pos[0] = 0.0;
    pos[1] = 0.05; /* the hook beside the loop, as above */
    AH_CHECK(ah_world_set_pallet(&w, pos, 0.0) == AH_OK);
    r0[2] = top + 0.05 + 0.33;
    ah_plant_state_init(&s, r0, th, 0.0);
    AH_CHECK(ah_world_set_state(&w, &s) == AH_OK);
    AH_CHECK(ah_world_truth(&w, &in, &tr) == AH_OK);
    e0 = e_prev = world_energy(&w, &tr);
    for (i = 0; i < 400; ++i) {
        AH_CHECK(ah_world_run(&w, &in, 1e-3, 2, &tr) == AH_OK);
        e = world_energy(&w, &tr);
        if (!(e < e_prev + 1e-6)) grew = 1;
        e_prev = e;
    }
    AH_CHECK(!grew);
    AH_CHECK(tr.pallet_contact == 15 && w.n_catches == 0);
    AH_CHECK(e_prev < e0 - 0.5 * wgt * 0.05 * 0.5);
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
    double r0[3] = {0.0, 0.0, 0.33}, th[2] = {0.0, 0.0}, total = 0.0, wgt, fz = 0.0, far[3] = {1.0, 0.0, 0.0};
    int i;

    test_contact_law();
    test_box_contact_law();

    ah_test_spec_vehicle(&p);
    test_pallet_obstacle(&p);
    ah_test_world_params(&wp);
    ah_plant_config_default(&cfg);
    memset(&in, 0, sizeof(in));
    AH_CHECK(ah_world_init(&w, &p, &cfg, &wp, 1u) == AH_OK);
    AH_CHECK(ah_world_set_pallet(&w, far, 0.0) == AH_OK); /* init puts it at the origin, under the vehicle */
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
