/* test_rotation.c — ah_rotation against scipy vectors (tests/vectors/rotation_vectors.py)
 * and against its own algebraic identities; the same file runs on the host and on
 * the Cortex-M7 under qemu. */
#include "ah_test.h"
#include "ah_vectors_rotation.h"

#include "aerohook/ah_math.h"
#include "aerohook/ah_rotation.h"

/* q and -q are the same rotation */
static void check_quat_near(const double *got, const double *want, double tol)
{
    double dp = 0.0, dm = 0.0;
    int i;
    for (i = 0; i < 4; ++i) {
        double a = fabs(got[i] - want[i]), b = fabs(got[i] + want[i]);
        if (a > dp) dp = a;
        if (b > dm) dm = b;
    }
    AH_CHECK_NEAR(dp < dm ? dp : dm, 0.0, tol);
}

void ah_suite_rotation(void)
{
    int k;
    for (k = 0; k < AHV_ROTATION_P_N; ++k) {
        const double *p = AHV_ROTATION_P + 4 * k, *q = AHV_ROTATION_Q + 4 * k;
        double out[4], r[9], v[3], rv[3], qc[4], one[4], om[16], qn[4];
        int i, j;

        ah_quat_mul(p, q, out);
        check_quat_near(out, AHV_ROTATION_PQ + 4 * k, 1e-14);

        ah_quat_rotate(q, AHV_ROTATION_V + 3 * k, v);
        AH_CHECK_ARRAY_NEAR(v, AHV_ROTATION_QV + 3 * k, 3, 1e-13);

        ah_quat_to_mat(q, r);
        AH_CHECK_ARRAY_NEAR(r, AHV_ROTATION_R + 9 * k, 9, 1e-14);

        ah_quat_from_mat(AHV_ROTATION_R + 9 * k, out);
        check_quat_near(out, q, 1e-13);

        ah_quat_conj(q, qc);
        ah_quat_mul(q, qc, one);
        AH_CHECK_NEAR(one[0], 1.0, 1e-15);
        AH_CHECK_NEAR(fabs(one[1]) + fabs(one[2]) + fabs(one[3]), 0.0, 1e-15);

        ah_quat_from_rotvec(AHV_ROTATION_RV + 3 * k, out);
        check_quat_near(out, AHV_ROTATION_Q_RV + 4 * k, 1e-14);
        ah_quat_to_rotvec(AHV_ROTATION_Q_RV + 4 * k, rv);
        AH_CHECK_ARRAY_NEAR(rv, AHV_ROTATION_RV + 3 * k, 3, 1e-9);

        ah_quat_propagate(q, AHV_ROTATION_OMEGA + 3 * k, AHV_ROTATION_DT[k], out);
        check_quat_near(out, AHV_ROTATION_Q_PROP + 4 * k, 1e-14);
        /* the matrix form of eq 3.16 gives the same quaternion */
        ah_quat_omega(AHV_ROTATION_OMEGA + 3 * k, AHV_ROTATION_DT[k], om);
        for (i = 0; i < 4; ++i) {
            qn[i] = 0.0;
            for (j = 0; j < 4; ++j) qn[i] += om[4 * i + j] * q[j];
        }
        check_quat_near(qn, AHV_ROTATION_Q_PROP + 4 * k, 1e-14);
    }
    for (k = 0; k < AHV_ROTATION_GRP_Q_N; ++k) {
        const double *dq = AHV_ROTATION_GRP_Q + 4 * k;
        double th[3], back[4];
        AH_CHECK(ah_grp_from_quat(dq, 1.0, 4.0, th) == AH_OK);
        AH_CHECK_ARRAY_NEAR(th, AHV_ROTATION_GRP_A1F4 + 3 * k, 3, 1e-12);
        AH_CHECK(ah_quat_from_grp(th, 1.0, 4.0, back) == AH_OK);
        check_quat_near(back, dq, 1e-13);
        AH_CHECK(ah_grp_from_quat(dq, 0.0, 2.0, th) == AH_OK);
        AH_CHECK_ARRAY_NEAR(th, AHV_ROTATION_GRP_A0F2 + 3 * k, 3, 1e-9);
        AH_CHECK(ah_quat_from_grp(th, 0.0, 2.0, back) == AH_OK);
        check_quat_near(back, dq, 1e-12);
    }
    {
        /* omega = 0: propagation is the identity to the last bit */
        double zero[3] = {0.0, 0.0, 0.0}, out[4];
        ah_quat_propagate(AHV_ROTATION_Q, zero, 0.01, out);
        AH_CHECK_ARRAY_NEAR(out, AHV_ROTATION_Q, 4, 1e-15);
    }
    for (k = 0; k < AHV_ROTATION_DH_IN_N; ++k) {
        const double *in = AHV_ROTATION_DH_IN + 4 * k;
        ah_dh_row_t row;
        double t[16];
        row.alpha = in[0]; row.a = in[1]; row.d = in[2]; row.theta_offset = 0.0;
        ah_dh_transform(&row, in[3], t);
        AH_CHECK_ARRAY_NEAR(t, AHV_ROTATION_DH_T + 16 * k, 16, 1e-14);
    }
}
