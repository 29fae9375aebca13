/* test_dynamics.c — ah_aba, ah_rnea, ah_mass_matrix and ah_kinematics against
 * Pinocchio vectors (tests/vectors/dynamics_vectors.py) for the default and a
 * perturbed vehicle, plus RNEA(ABA(u)) == u and the rejection of bad input; the
 * same file runs on the host and on the Cortex-M7 under qemu. */
#include <string.h>

#include "ah_test.h"
#include "ah_vectors_dynamics.h"

#include "aerohook/ah_dynamics.h"
#include "aerohook/ah_kinematics.h"

static void vehicle_from_vectors(int v, ah_vehicle_t *p)
{
    int b, i;
    memset(p, 0, sizeof(*p));
    p->gravity = AHV_DYNAMICS_VEH_GRAVITY[v];
    for (b = 0; b < AH_NUM_BODIES; ++b) {
        p->bodies[b].mass = AHV_DYNAMICS_VEH_MASS[3 * v + b];
        for (i = 0; i < 3; ++i) p->bodies[b].com[i] = AHV_DYNAMICS_VEH_COM[9 * v + 3 * b + i];
        for (i = 0; i < 9; ++i) p->bodies[b].inertia[i] = AHV_DYNAMICS_VEH_INERTIA[27 * v + 9 * b + i];
    }
    for (b = 0; b < AH_NUM_DH; ++b) {
        const double *r = AHV_DYNAMICS_VEH_DH + 12 * v + 4 * b;
        p->dh[b].alpha = r[0];
        p->dh[b].a = r[1];
        p->dh[b].d = r[2];
        p->dh[b].theta_offset = r[3];
    }
}

static double max_abs(const double *x, int n)
{
    double m = 0.0;
    int i;
    for (i = 0; i < n; ++i)
        if (fabs(x[i]) > m) m = fabs(x[i]);
    return m;
}

static void check_bad_input(const ah_vehicle_t *p)
{
    double xi[9] = {0, 0, 1, 1, 0, 0, 0, 0.1, 0.2}, nu[8] = {0}, u[8] = {0}, out[8], M[64];
    ah_kin_t k;
    ah_dyn_model_t m;
    int i;
    for (i = 0; i < 8; ++i) out[i] = 123.0;
    nu[4] = NAN;
    AH_CHECK(ah_aba(p, xi, nu, u, out) == AH_ERR_NONFINITE);
    AH_CHECK(ah_rnea(p, xi, nu, u, out) == AH_ERR_NONFINITE);
    nu[4] = 0.0;
    u[7] = INFINITY;
    AH_CHECK(ah_aba(p, xi, nu, u, out) == AH_ERR_NONFINITE);
    for (i = 0; i < 8; ++i) AH_CHECK(out[i] == 123.0); /* outputs untouched */
    u[7] = 0.0;
    xi[8] = NAN;
    M[0] = 7.0;
    k.hook_W[0] = 7.0;
    AH_CHECK(ah_mass_matrix(p, xi, M) == AH_ERR_NONFINITE);
    AH_CHECK(ah_kinematics(p, xi, &k) == AH_ERR_NONFINITE);
    AH_CHECK(M[0] == 7.0 && k.hook_W[0] == 7.0);
    xi[8] = 0.0;
    xi[3] = 0.0; /* zero quaternion */
    AH_CHECK(ah_aba(p, xi, nu, u, out) == AH_ERR_SINGULAR);
    AH_CHECK(ah_aba(NULL, xi, nu, u, out) == AH_ERR_ARG);
    {
        ah_vehicle_t bad = *p;
        bad.bodies[1].mass = 0.0;
        AH_CHECK(ah_dyn_model_from_vehicle(&bad, &m) == AH_ERR_RANGE);
    }
}

void ah_suite_dynamics(void)
{
    int v, s;
    for (v = 0; v < AHV_DYNAMICS_VEH_GRAVITY_N; ++v) {
        ah_vehicle_t p;
        ah_dyn_model_t m;
        int per = AHV_DYNAMICS_XI_N / AHV_DYNAMICS_VEH_GRAVITY_N;
        vehicle_from_vectors(v, &p);
        AH_CHECK(ah_dyn_model_from_vehicle(&p, &m) == AH_OK);
        for (s = v * per; s < (v + 1) * per; ++s) {
            const double *xi = AHV_DYNAMICS_XI + 9 * s, *nu = AHV_DYNAMICS_NU + 8 * s, *u = AHV_DYNAMICS_U + 8 * s;
            const double *want = AHV_DYNAMICS_NU_DOT + 8 * s, *Mw = AHV_DYNAMICS_M + 64 * s;
            double nd[8], ub[8], back[8], M[64], tol;
            ah_kin_t k;
            int i, j;

            AH_CHECK(ah_aba(&p, xi, nu, u, nd) == AH_OK);
            tol = 1e-9 * (1.0 + max_abs(want, 8));
            AH_CHECK_ARRAY_NEAR(nd, want, 8, tol);
            AH_CHECK(ah_aba_md(&m, xi, nu, u, back) == AH_OK);
            AH_CHECK_ARRAY_NEAR(back, nd, 8, 0.0); /* the entry point is the model call */

            AH_CHECK(ah_rnea(&p, xi, nu, AHV_DYNAMICS_NU_DOT_IN + 8 * s, ub) == AH_OK);
            tol = 1e-9 * (1.0 + max_abs(AHV_DYNAMICS_U_RNEA + 8 * s, 8));
            AH_CHECK_ARRAY_NEAR(ub, AHV_DYNAMICS_U_RNEA + 8 * s, 8, tol);

            AH_CHECK(ah_rnea(&p, xi, nu, nd, back) == AH_OK);
            AH_CHECK_ARRAY_NEAR(back, u, 8, 1e-10 * (1.0 + max_abs(u, 8)));

            AH_CHECK(ah_mass_matrix(&p, xi, M) == AH_OK);
            AH_CHECK_ARRAY_NEAR(M, Mw, 64, 1e-12 * max_abs(Mw, 64));
            for (i = 0; i < 8; ++i)
                for (j = 0; j < i; ++j) AH_CHECK(M[8 * i + j] == M[8 * j + i]);

            AH_CHECK(ah_kinematics(&p, xi, &k) == AH_OK);
            AH_CHECK_ARRAY_NEAR(k.com_W, AHV_DYNAMICS_COM_W + 9 * s, 9, 1e-12);
            AH_CHECK_ARRAY_NEAR(k.hook_W, AHV_DYNAMICS_HOOK_W + 3 * s, 3, 1e-12);
        }
        if (v == 0) check_bad_input(&p);
    }
}
