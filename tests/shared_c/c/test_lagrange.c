/* test_lagrange.c — the Euler-Lagrange model (ah_lagrange) against Pinocchio's vectors
 * (tests/vectors/lagrange_vectors.py: two vehicles, high rates, any attitude) and
 * its own laws: v-independence, the quaternion constraint at second order,
 * inverse(forward) = identity, M symmetric positive definite, M_dot - 2C skew.
 * Runs on the host and on the Cortex-M7 under qemu. */
#include <string.h>

#include "ah_test.h"
#include "ah_vectors_lagrange.h"

#include "aerohook/ah_lagrange.h"
#include "aerohook/ah_math.h"

static void fill_vehicle(int k, ah_vehicle_t *p)
{
    int b, j;
    memset(p, 0, sizeof(*p));
    p->gravity = AHV_LAGRANGE_VEH_GRAVITY[k];
    for (b = 0; b < 3; ++b) {
        p->bodies[b].mass = AHV_LAGRANGE_VEH_MASS[3 * k + b];
        for (j = 0; j < 3; ++j) p->bodies[b].com[j] = AHV_LAGRANGE_VEH_COM[9 * k + 3 * b + j];
        for (j = 0; j < 9; ++j) p->bodies[b].inertia[j] = AHV_LAGRANGE_VEH_INERTIA[27 * k + 9 * b + j];
        p->dh[b].alpha = AHV_LAGRANGE_VEH_DH[12 * k + 4 * b];
        p->dh[b].a = AHV_LAGRANGE_VEH_DH[12 * k + 4 * b + 1];
        p->dh[b].d = AHV_LAGRANGE_VEH_DH[12 * k + 4 * b + 2];
        p->dh[b].theta_offset = AHV_LAGRANGE_VEH_DH[12 * k + 4 * b + 3];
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
    double xi[9], xd[9], u[8], out[9], M[81];
    int i;
    for (i = 0; i < 9; ++i) {
        xi[i] = AHV_LAGRANGE_XI[i];
        xd[i] = AHV_LAGRANGE_XI_DOT[i];
        out[i] = 7.0;
    }
    for (i = 0; i < 8; ++i) u[i] = AHV_LAGRANGE_U[i];
    xi[8] = NAN;
    AH_CHECK(ah_lagrange_fd(p, 1.0, xi, xd, u, out) == AH_ERR_NONFINITE);
    for (i = 0; i < 9; ++i) AH_CHECK(out[i] == 7.0); /* untouched */
    xi[8] = AHV_LAGRANGE_XI[8];
    u[2] = INFINITY;
    AH_CHECK(ah_lagrange_fd(p, 1.0, xi, xd, u, out) == AH_ERR_NONFINITE);
    u[2] = AHV_LAGRANGE_U[2];
    AH_CHECK(ah_lagrange_fd(p, 0.0, xi, xd, u, out) == AH_ERR_ARG);
    AH_CHECK(ah_lagrange_fd(p, -1.0, xi, xd, u, out) == AH_ERR_ARG);
    AH_CHECK(ah_lagrange_fd(p, NAN, xi, xd, u, out) == AH_ERR_NONFINITE);
    AH_CHECK(ah_lagrange_fd(0, 1.0, xi, xd, u, out) == AH_ERR_ARG);
    AH_CHECK(ah_lagrange_id(p, 1.0, xi, xd, 0, u) == AH_ERR_ARG);
    for (i = 3; i < 7; ++i) xi[i] = 0.0;
    AH_CHECK(ah_lagrange_mass(p, 1.0, xi, M) == AH_ERR_SINGULAR);
    AH_CHECK(ah_lagrange_fd(p, 1.0, xi, xd, u, out) == AH_ERR_SINGULAR);
    for (i = 0; i < 9; ++i) AH_CHECK(out[i] == 7.0);
}

void ah_suite_lagrange(void)
{
    static const double vs[3] = {1.0, 0.01, 100.0};
    static double dM[729];
    ah_vehicle_t veh;
    int per = AHV_LAGRANGE_XI_N / AHV_LAGRANGE_VEH_GRAVITY_N, k;

    for (k = 0; k < AHV_LAGRANGE_XI_N; ++k) {
        const double *xi = AHV_LAGRANGE_XI + 9 * k, *xd = AHV_LAGRANGE_XI_DOT + 9 * k;
        const double *u = AHV_LAGRANGE_U + 8 * k, *want = AHV_LAGRANGE_XI_DDOT + 9 * k;
        double xdd[9], ub[8], M[81], M2[81], L[81], C[81], e_kin, e_pot, s, qd2;
        double scale = max_abs(want, 9);
        int i, j, n, iv;

        fill_vehicle(k / per, &veh);
        AH_CHECK(ah_vehicle_total_mass(&veh) > 0.0);
        for (iv = 0; iv < 3; ++iv) {
            /* forward dynamics = Pinocchio's ABA, whatever v (eq 3.55) */
            AH_CHECK(ah_lagrange_fd(&veh, vs[iv], xi, xd, u, xdd) == AH_OK);
            for (i = 0; i < 9; ++i) AH_CHECK_NEAR(xdd[i], want[i], 1e-9 * scale);
            /* the quaternion constraint differentiated twice (eq 3.72) */
            s = 0.0;
            qd2 = 0.0;
            for (i = 3; i < 7; ++i) {
                s += xi[i] * xdd[i];
                qd2 += xd[i] * xd[i];
            }
            AH_CHECK_NEAR(s, -qd2, 1e-12 * (qd2 + 1.0));
            /* inverse dynamics (eq 3.77) of Pinocchio's accelerations gives u back */
            AH_CHECK(ah_lagrange_id(&veh, vs[iv], xi, xd, want, ub) == AH_OK);
            for (i = 0; i < 8; ++i) AH_CHECK_NEAR(ub[i], u[i], 1e-9 * max_abs(u, 8));
            /* energies (eqs 3.52, 3.53) = Pinocchio's */
            AH_CHECK(ah_lagrange_energy(&veh, vs[iv], xi, xd, &e_kin, &e_pot) == AH_OK);
            AH_CHECK_NEAR(e_kin, AHV_LAGRANGE_E_KIN[k], 1e-12 * AHV_LAGRANGE_E_KIN[k]);
            AH_CHECK_NEAR(e_pot, AHV_LAGRANGE_E_POT[k], 1e-12 * (fabs(AHV_LAGRANGE_E_POT[k]) + 1.0));
        }

        /* M symmetric positive definite; mass_deriv and terms agree with mass */
        AH_CHECK(ah_lagrange_mass(&veh, 1.0, xi, M) == AH_OK);
        AH_CHECK(ah_lagrange_mass_deriv(&veh, 1.0, xi, M2, dM) == AH_OK);
        for (i = 0; i < 81; ++i) {
            AH_CHECK(M[i] == M2[i]);
            L[i] = M[i];
        }
        for (i = 0; i < 9; ++i)
            for (j = 0; j < i; ++j) AH_CHECK(M[9 * i + j] == M[9 * j + i]);
        AH_CHECK(ah_chol(L, 9) == AH_OK);
        for (i = 0; i < 3 * 81; ++i) AH_CHECK(dM[i] == 0.0); /* M does not depend on r_W */

        /* skew symmetry of M_dot - 2C (M_dot = sum_k dM/dxi_k xi_dot_k) */
        AH_CHECK(ah_lagrange_terms(&veh, 1.0, xi, xd, 0, C, 0) == AH_OK);
        {
            double nm = 0.0, bad = 0.0;
            for (i = 0; i < 9; ++i)
                for (j = 0; j < 9; ++j) {
                    double mdij = 0.0, mdji = 0.0;
                    for (n = 0; n < 9; ++n) {
                        mdij += dM[81 * n + 9 * i + j] * xd[n];
                        mdji += dM[81 * n + 9 * j + i] * xd[n];
                    }
                    if (fabs(mdij) > nm) nm = fabs(mdij);
                    if (fabs(mdij - 2.0 * C[9 * i + j] + mdji - 2.0 * C[9 * j + i]) > bad)
                        bad = fabs(mdij - 2.0 * C[9 * i + j] + mdji - 2.0 * C[9 * j + i]);
                }
            AH_CHECK_NEAR(bad, 0.0, 1e-12 * nm);
        }
    }
    fill_vehicle(0, &veh);
    check_bad_input(&veh);
}
