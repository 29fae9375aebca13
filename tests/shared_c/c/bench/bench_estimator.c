/* bench_estimator.c — cost of the estimator's calls: one predict (39 sigma points
 * through eqs 5.25-5.27 / 5.34 + eq 5.12), one encoder update (linear Kalman update),
 * one camera update (unscented, 6-D), one magnetometer update and predict + encoder
 * update together (goal on the Cortex-M7: < 60,000 instructions). */
#include "ah_bench.h"

#include <string.h>

#include "aerohook/ah_est.h"

#define REPS 7
#define CALLS 50

static ah_est_t est;
static ah_est_params_t prm;

static void setup(void)
{
    ah_vehicle_t v;
    static const double q0[4] = {0.99, 0.05, -0.03, 0.1};
    memset(&v, 0, sizeof(v));
    v.gravity = 9.80665;
    v.gyro_noise_density = 6.632e-5;
    v.accel_noise_density = 6.865e-4;
    v.gyro_bias_walk = 1e-5;
    v.accel_bias_walk = 1e-4;
    v.encoder_counts = 4096.0;
    v.camera_pos_B[0] = 0.05;
    v.camera_pos_B[2] = -0.04;
    v.camera_q_BC[1] = 1.0;
    v.joint_min[0] = -3.14159;
    v.joint_min[1] = -2.0944;
    v.joint_max[0] = 3.14159;
    v.joint_max[1] = 2.0944;
    ah_est_default_params(&v, &prm);
    prm.gating = 0; /* every call does the full work */
    ah_est_init(&est, &prm, q0, NULL, NULL);
}

static void report(const char *name, double *t)
{
    ah_bench_report(name, ah_bench_median(t, REPS), REPS, CALLS);
}

void ah_suite_estimator(void)
{
    double t[REPS], t2[REPS];
    double g[3] = {0.01, -0.02, 0.3}, a[3] = {0.1, -0.05, 9.81}, th[2] = {0.1, 0.2}, thd[2] = {0.0, 0.1};
    double pc[3] = {0.05, 0.0, -0.04}, qc[4] = {0.0, 1.0, 0.0, 0.0}, m[3] = {0.0, 0.2, -0.43};
    int r, k;

    setup();
    for (r = 0; r < REPS; ++r) {
        unsigned long long t0 = ah_test_counter();
        for (k = 0; k < CALLS; ++k) {
            a[0] += 1e-6; /* never bit-identical: no stuck-accelerometer path */
            ah_est_predict(&est, &prm, g, a, 1e-3);
        }
        t[r] = (double)(ah_test_counter() - t0) / CALLS;
    }
    report("ah_est_predict", t);

    for (r = 0; r < REPS; ++r) {
        unsigned long long t0 = ah_test_counter();
        for (k = 0; k < CALLS; ++k) ah_est_update_encoders(&est, &prm, th, thd);
        t2[r] = (double)(ah_test_counter() - t0) / CALLS;
    }
    report("ah_est_update_encoders", t2);

    for (r = 0; r < REPS; ++r) {
        unsigned long long t0 = ah_test_counter();
        for (k = 0; k < CALLS; ++k) {
            a[0] += 1e-6;
            ah_est_predict(&est, &prm, g, a, 1e-3);
            ah_est_update_encoders(&est, &prm, th, thd);
        }
        t[r] = (double)(ah_test_counter() - t0) / CALLS;
    }
    report("predict + encoder update", t);

    for (r = 0; r < REPS; ++r) {
        unsigned long long t0 = ah_test_counter();
        for (k = 0; k < CALLS; ++k) ah_est_update_camera(&est, &prm, pc, qc, 0.02);
        t[r] = (double)(ah_test_counter() - t0) / CALLS;
    }
    report("ah_est_update_camera", t);

    for (r = 0; r < REPS; ++r) {
        unsigned long long t0 = ah_test_counter();
        for (k = 0; k < CALLS; ++k) ah_est_update_mag(&est, &prm, m);
        t[r] = (double)(ah_test_counter() - t0) / CALLS;
    }
    report("ah_est_update_mag", t);
}
