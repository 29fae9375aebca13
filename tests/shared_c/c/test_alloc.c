/* test_alloc.c — the allocation's armed throttle range (ah_alloc_t.u_min / u_max,
 * parameters ESC_THR_MIN / ESC_THR_MAX):
 *  - ah_alloc_init leaves the full 0..100 % range;
 *  - with a narrowed range every rotor thrust lies in [f(u_min), f(u_max)] with
 *    f(u) = k_t (k_r V/V_nom u)^2 computed here from the vehicle (eq 3.24), and every
 *    throttle in [u_min, u_max], over a grid of wrenches that saturate every way;
 *  - the priorities hold inside the narrowed range: roll/pitch kept exactly while
 *    yaw is reduced or the thrust shifted, roll/pitch scaled along their direction
 *    only when they cannot fit;
 *  - an invalid range (reversed, outside 0..100, NaN) is refused and out untouched. */
#include <math.h>
#include <string.h>

#include "ah_test.h"
#include "ah_test_vehicle.h"

#include "aerohook/ah_alloc.h"

/* thrust of one rotor at throttle u [%] and battery voltage v (v <= 0: nominal), eq 3.24 */
static double rotor_thrust(const ah_vehicle_t *p, double u, double v)
{
    double w = p->k_r * (v > 0.0 ? v / p->battery_nominal : 1.0) * u;
    return p->k_t * w * w;
}

static void check_in_range(const ah_vehicle_t *p, const ah_alloc_t *al, const ah_alloc_result_t *r, double v)
{
    double fmin = rotor_thrust(p, al->u_min, v), fmax = rotor_thrust(p, al->u_max, v);
    int i;
    for (i = 0; i < AH_NUM_ROTORS; ++i) {
        AH_CHECK(r->f[i] >= fmin * (1.0 - 1e-12) && r->f[i] <= fmax * (1.0 + 1e-12));
        AH_CHECK(r->u[i] >= al->u_min - 1e-9 && r->u[i] <= al->u_max + 1e-9);
    }
}

static void test_default_range_is_full(const ah_vehicle_t *p)
{
    ah_alloc_t al;
    AH_CHECK(ah_alloc_init(&al, p) == AH_OK);
    AH_CHECK(al.u_min == 0.0 && al.u_max == 100.0);
    AH_CHECK(ah_alloc_throttle(&al, 0.0, 0.0) == 0.0);
    AH_CHECK(ah_alloc_throttle(&al, 1e6, 0.0) == 100.0);
}

static void test_every_output_inside_a_narrowed_range(const ah_vehicle_t *p)
{
    static const double volts[3] = {0.0, 14.0, 16.8};
    ah_alloc_t al;
    ah_alloc_result_t r;
    int iv, it, ir, iy;
    AH_CHECK(ah_alloc_init(&al, p) == AH_OK);
    al.u_min = 12.0;
    al.u_max = 85.0;
    for (iv = 0; iv < 3; ++iv)
        for (it = 0; it <= 8; ++it)          /* collective 0 .. 60 N: below idle to beyond the ceiling */
            for (ir = -2; ir <= 2; ++ir)     /* roll / pitch up to +-4 N m: beyond what fits */
                for (iy = -2; iy <= 2; ++iy) { /* yaw up to +-2 N m */
                    double w[4];
                    w[0] = 7.5 * it;
                    w[1] = 2.0 * ir;
                    w[2] = -1.0 * ir + 0.5 * iy;
                    w[3] = 1.0 * iy;
                    AH_CHECK(ah_alloc_solve(&al, w, volts[iv], &r) == AH_OK);
                    check_in_range(p, &al, &r, volts[iv]);
                }
    /* the throttle conversion alone clamps to the range too */
    AH_CHECK(ah_alloc_throttle(&al, 0.0, 0.0) == 12.0);
    AH_CHECK(ah_alloc_throttle(&al, -1.0, 14.0) == 12.0);
    AH_CHECK(ah_alloc_throttle(&al, 1e6, 14.0) == 85.0);
    AH_CHECK_NEAR(ah_alloc_throttle(&al, rotor_thrust(p, 40.0, 14.0), 14.0), 40.0, 1e-9);
}

static void test_priorities_inside_the_range(const ah_vehicle_t *p)
{
    ah_alloc_t al;
    ah_alloc_result_t r;
    double hover = 15.5, w[4];
    AH_CHECK(ah_alloc_init(&al, p) == AH_OK);
    al.u_min = 20.0;
    al.u_max = 75.0;
    /* a request well inside the range is met exactly */
    w[0] = hover; w[1] = 0.1; w[2] = -0.1; w[3] = 0.02;
    AH_CHECK(ah_alloc_solve(&al, w, 0.0, &r) == AH_OK);
    AH_CHECK(r.flags == 0);
    AH_CHECK_ARRAY_NEAR(r.achieved, w, 4, 1e-9);
    /* too much yaw at hover: yaw gives way, thrust and roll/pitch stay */
    w[0] = hover; w[1] = 0.3; w[2] = 0.2; w[3] = 3.0;
    AH_CHECK(ah_alloc_solve(&al, w, 0.0, &r) == AH_OK);
    AH_CHECK((r.flags & AH_ALLOC_YAW_REDUCED) && !(r.flags & AH_ALLOC_RP_REDUCED));
    AH_CHECK_ARRAY_NEAR(r.achieved, w, 3, 1e-9);
    AH_CHECK(r.achieved[3] > 0.0 && r.achieved[3] < 3.0);
    check_in_range(p, &al, &r, 0.0);
    /* at a collective below the idle range, roll still fits: the thrust is shifted up
     * (to at least 4 rotors at u_min) and roll/pitch are kept */
    w[0] = 0.5; w[1] = 0.4; w[2] = 0.0; w[3] = 0.0;
    AH_CHECK(ah_alloc_solve(&al, w, 0.0, &r) == AH_OK);
    AH_CHECK((r.flags & AH_ALLOC_THRUST_SHIFTED) && !(r.flags & AH_ALLOC_RP_REDUCED));
    AH_CHECK(r.achieved[0] >= 4.0 * rotor_thrust(p, 20.0, 0.0) * (1.0 - 1e-12));
    AH_CHECK_NEAR(r.achieved[1], 0.4, 1e-9);
    AH_CHECK_NEAR(r.achieved[2], 0.0, 1e-9);
    check_in_range(p, &al, &r, 0.0);
    /* above the ceiling: shifted down */
    w[0] = 60.0; w[1] = 0.0; w[2] = 0.2; w[3] = 0.0;
    AH_CHECK(ah_alloc_solve(&al, w, 0.0, &r) == AH_OK);
    AH_CHECK(r.flags & AH_ALLOC_THRUST_SHIFTED);
    AH_CHECK(r.achieved[0] <= 4.0 * rotor_thrust(p, 75.0, 0.0));
    AH_CHECK_NEAR(r.achieved[2], 0.2, 1e-9);
    /* roll/pitch that cannot fit in the narrow band: scaled, direction kept */
    w[0] = hover; w[1] = 3.0; w[2] = 1.5; w[3] = 0.0;
    AH_CHECK(ah_alloc_solve(&al, w, 0.0, &r) == AH_OK);
    AH_CHECK(r.flags & AH_ALLOC_RP_REDUCED);
    AH_CHECK(r.achieved[1] > 0.0 && r.achieved[1] < 3.0);
    AH_CHECK_NEAR(r.achieved[1] / r.achieved[2], 2.0, 1e-6);
    check_in_range(p, &al, &r, 0.0);
}

static void test_bad_range_is_refused(const ah_vehicle_t *p)
{
    static const double bad[5][2] = {{50.0, 50.0}, {60.0, 40.0}, {-1.0, 100.0}, {0.0, 100.5}, {0.0, 0.0}};
    ah_alloc_t al;
    ah_alloc_result_t r;
    double w[4] = {15.0, 0.0, 0.0, 0.0};
    int k;
    AH_CHECK(ah_alloc_init(&al, p) == AH_OK);
    for (k = 0; k < 5; ++k) {
        al.u_min = bad[k][0];
        al.u_max = bad[k][1];
        memset(&r, 0x5A, sizeof r);
        AH_CHECK(ah_alloc_solve(&al, w, 0.0, &r) == AH_ERR_RANGE);
        AH_CHECK(r.flags == 0x5A5A5A5A);  /* untouched */
    }
    al.u_min = NAN;
    al.u_max = 100.0;
    AH_CHECK(ah_alloc_solve(&al, w, 0.0, &r) == AH_ERR_RANGE);
    /* the throttle conversion falls back to 0..100 on a bad range */
    AH_CHECK(ah_alloc_throttle(&al, 1e6, 0.0) == 100.0);
    AH_CHECK(ah_alloc_throttle(&al, 0.0, 0.0) == 0.0);
}

static void test_degenerate_narrow_range_stays_inside(const ah_vehicle_t *p)
{
    /* 99..100 %: narrower than the asymmetric geometry's thrust spread, so not even
     * pure thrust fits with all four rotors inside; the outputs still never leave it */
    ah_alloc_t al;
    ah_alloc_result_t r;
    double w[4] = {15.0, 0.5, -0.5, 0.2};
    AH_CHECK(ah_alloc_init(&al, p) == AH_OK);
    al.u_min = 99.0;
    al.u_max = 100.0;
    AH_CHECK(ah_alloc_solve(&al, w, 0.0, &r) == AH_OK);
    check_in_range(p, &al, &r, 0.0);
}

void ah_suite_alloc(void)
{
    ah_vehicle_t p;
    ah_test_spec_vehicle(&p);
    test_default_range_is_full(&p);
    test_every_output_inside_a_narrowed_range(&p);
    test_priorities_inside_the_range(&p);
    test_bad_range_is_refused(&p);
    test_degenerate_narrow_range_stays_inside(&p);
}
