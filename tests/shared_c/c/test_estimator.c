/* test_estimator.c — the estimator (ah_est*.c) and the unscented transform (ah_ut.c)
 * against vectors from the independent numpy reference and filterpy
 * (tests/vectors/estimator_vectors.py), so the Cortex-M7 under qemu is shown to
 * compute the same numbers as the host; plus the input-rejection contract. */
#include "ah_test.h"
#include "ah_vectors_estimator.h"

#include <string.h>

#include "aerohook/ah_est.h"
#include "aerohook/ah_rng.h"
#include "aerohook/ah_ut.h"

static ah_est_t est; /* 22 kB: kept off the target's stack */

static void check_quat(const double *got, const double *want, double tol)
{
    double dp = 0.0, dm = 0.0;
    int i;
    for (i = 0; i < 4; ++i) {
        if (fabs(got[i] - want[i]) > dp) dp = fabs(got[i] - want[i]);
        if (fabs(got[i] + want[i]) > dm) dm = fabs(got[i] + want[i]);
    }
    AH_CHECK_NEAR(dp < dm ? dp : dm, 0.0, tol);
}

static void params_from_vectors(ah_est_params_t *p)
{
    ah_vehicle_t v;
    const double *a = AHV_ESTIMATOR_VEHICLE;
    int i;
    memset(&v, 0, sizeof(v));
    v.gravity = a[0];
    v.gyro_noise_density = a[1];
    v.accel_noise_density = a[2];
    v.gyro_bias_walk = a[3];
    v.accel_bias_walk = a[4];
    v.encoder_counts = a[5];
    for (i = 0; i < 3; ++i) v.camera_pos_B[i] = a[6 + i];
    for (i = 0; i < 4; ++i) v.camera_q_BC[i] = a[9 + i];
    v.joint_min[0] = a[13];
    v.joint_min[1] = a[14];
    v.joint_max[0] = a[15];
    v.joint_max[1] = a[16];
    ah_est_default_params(&v, p);
}

static void test_flight(void)
{
    ah_est_params_t p;
    int k, st;
    params_from_vectors(&p);
    AH_CHECK(ah_est_init(&est, &p, AHV_ESTIMATOR_Q0, AHV_ESTIMATOR_X0, AHV_ESTIMATOR_P0) == AH_OK);
    for (k = 0; k < AHV_ESTIMATOR_GYRO_N; ++k) {
        int what = (int)AHV_ESTIMATOR_WHAT[k];
        st = ah_est_predict(&est, &p, AHV_ESTIMATOR_GYRO + 3 * k, AHV_ESTIMATOR_ACCEL + 3 * k, AHV_ESTIMATOR_DT[0]);
        AH_CHECK(st == AH_OK);
        if (what & 1) AH_CHECK(ah_est_update_encoders(&est, &p, AHV_ESTIMATOR_ENC + 4 * k, AHV_ESTIMATOR_ENC + 4 * k + 2) == AH_OK);
        if (what & 2)
            AH_CHECK(ah_est_update_camera(&est, &p, AHV_ESTIMATOR_CAM_P + 3 * k, AHV_ESTIMATOR_CAM_Q + 4 * k,
                                          AHV_ESTIMATOR_AGE[0]) == AH_OK);
        if (what & 4) AH_CHECK(ah_est_update_mag(&est, &p, AHV_ESTIMATOR_MAG + 3 * k) == AH_OK);
        if (k + 1 == AHV_ESTIMATOR_GYRO_N / 2) {
            AH_CHECK_ARRAY_NEAR(est.x, AHV_ESTIMATOR_MID_X, AH_EST_N, 1e-11);
            check_quat(est.q, AHV_ESTIMATOR_MID_Q, 1e-12);
            AH_CHECK_ARRAY_NEAR(est.P, AHV_ESTIMATOR_MID_P, AH_EST_N * AH_EST_N, 1e-13);
        }
    }
    AH_CHECK_ARRAY_NEAR(est.x, AHV_ESTIMATOR_END_X, AH_EST_N, 1e-11);
    check_quat(est.q, AHV_ESTIMATOR_END_Q, 1e-12);
    AH_CHECK_ARRAY_NEAR(est.P, AHV_ESTIMATOR_END_P, AH_EST_N * AH_EST_N, 1e-13);
}

static void test_rejections(void)
{
    ah_est_params_t p;
    double x[AH_EST_N], q[4], nan_g[3] = {0.0, 0.0, 0.0}, a[3] = {0.0, 0.0, 9.8};
    double far[3] = {2.0, 0.0, 0.0}, cam_q[4] = {1.0, 0.0, 0.0, 0.0}, zero3[3] = {0.0, 0.0, 0.0};
    params_from_vectors(&p);
    AH_CHECK(ah_est_init(&est, &p, AHV_ESTIMATOR_Q0, AHV_ESTIMATOR_X0, AHV_ESTIMATOR_P0) == AH_OK);
    memcpy(x, est.x, sizeof(x));
    memcpy(q, est.q, sizeof(q));
    nan_g[1] = NAN;
    AH_CHECK(ah_est_predict(&est, &p, nan_g, a, 1e-3) == AH_ERR_NONFINITE);
    nan_g[1] = 0.0;
    AH_CHECK(ah_est_predict(&est, &p, nan_g, a, 0.0) == AH_ERR_RANGE);
    memcpy(x, est.x, sizeof(x));
    memcpy(q, est.q, sizeof(q));
    /* camera frame 2 m away from the (p ~ 0.01 m) estimate: gated */
    AH_CHECK(ah_est_update_camera(&est, &p, far, cam_q, 0.0) == AH_EST_GATED);
    AH_CHECK(memcmp(x, est.x, sizeof(x)) == 0 && memcmp(q, est.q, sizeof(q)) == 0);
    AH_CHECK(ah_est_update_mag(&est, &p, zero3) == AH_ERR_RANGE);
    AH_CHECK(est.stats[AH_EST_IMU].invalid == 2 && est.stats[AH_EST_CAMERA].gated == 1);
    AH_CHECK((est.faults & AH_EST_FAULT_IMU_INPUT) && (est.faults & AH_EST_FAULT_GATED));
}

static void test_ut(void)
{
    ah_ut_weights_t w;
    double l[16], chi[9 * 4], y[9 * 2], m[2], pyy[4];
    int i;
    AH_CHECK(ah_ut_weights(4, 0.5, 2.0, 1.0, &w) == AH_OK);
    AH_CHECK(ah_ut_sigma_points(&w, AHV_ESTIMATOR_UT_X, AHV_ESTIMATOR_UT_P, l, chi) == AH_OK);
    AH_CHECK_ARRAY_NEAR(chi, AHV_ESTIMATOR_UT_SIGMA, 36, 1e-13);
    for (i = 0; i < 9; ++i) {
        const double *c = chi + 4 * i;
        y[2 * i] = c[0] * c[0] * c[0] - c[1];
        y[2 * i + 1] = sin(c[2]) * c[3];
    }
    AH_CHECK(ah_ut_mean_cov(&w, 2, y, m, pyy) == AH_OK);
    AH_CHECK_ARRAY_NEAR(m, AHV_ESTIMATOR_UT_MEAN, 2, 1e-12);
    AH_CHECK_ARRAY_NEAR(pyy, AHV_ESTIMATOR_UT_COV, 4, 1e-12);
}

static void test_rng(void)
{
    ah_rng_t a, b;
    double s = 0.0, s2 = 0.0;
    int i;
    ah_rng_seed(&a, 99);
    ah_rng_seed(&b, 99);
    for (i = 0; i < 2000; ++i) {
        double x = ah_rng_normal(&a);
        AH_CHECK(x == ah_rng_normal(&b)); /* same seed, same stream */
        s += x;
        s2 += x * x;
    }
    AH_CHECK_NEAR(s / 2000.0, 0.0, 0.1);
    AH_CHECK_NEAR(s2 / 2000.0, 1.0, 0.1);
}

void ah_suite_estimator(void)
{
    test_ut();
    test_rng();
    test_flight();
    test_rejections();
}
