/* test_est_delay.c — delayed camera fusion (ah_est_history.c) against its reference:
 * the same filter fed the same IMU samples, each camera frame fused at the step it
 * was exposed (zero latency). A frame fused L steps later through the history must
 * leave the filter where the reference is (position, velocity, attitude, gyro bias),
 * far closer than the same late frames fused as if fresh; frames beyond the horizon
 * or stamped in the future are refused and counted, and leave the state untouched.
 *
 * Truth with known constants: a constant body rate (q(t) = q0 (x) exp(w t), eq 3.16),
 * sinusoidal position, the specific force R^T (a_W + g z) (eq 3.89), a constant gyro
 * bias the filter has to find, white noise at the model's densities (seed 7). */
#include "ah_test.h"
#include "ah_test_vehicle.h"

#include <string.h>

#include "aerohook/ah_est.h"
#include "aerohook/ah_est_history.h"
#include "aerohook/ah_rng.h"
#include "aerohook/ah_rotation.h"

#define DT 0.001
#define STEPS 4000
#define CAM_EVERY 33
#define MAXLAT 300

static ah_est_t ref, dly, naive; /* 22 kB each: off the target's stack */
static ah_est_hist_t h_ref, h_dly, h_naive;
static double frame_p[STEPS / CAM_EVERY + 2][3], frame_q[STEPS / CAM_EVERY + 2][4];

static const double W_B[3] = {0.3, -0.2, 0.4};       /* body rate [rad/s] */
static const double BIAS_G[3] = {0.01, -0.006, 0.008}; /* gyro bias [rad/s] */

static void truth(double t, double p[3], double q[4], double f_B[3])
{
    static const double amp[3] = {0.4, 0.3, 0.2}, om[3] = {1.1, 0.7, 1.6};
    double q0[4] = {1.0, 0.0, 0.0, 0.0}, a_W[3];
    int k;
    for (k = 0; k < 3; ++k) {
        p[k] = amp[k] * sin(om[k] * t);
        a_W[k] = -amp[k] * om[k] * om[k] * sin(om[k] * t);
    }
    p[2] += 1.0;
    ah_quat_propagate(q0, W_B, t, q);
    a_W[2] += 9.80665; /* specific force: a_W - g_W */
    ah_quat_rotate_inv(q, a_W, f_B);
}

static void start(ah_est_t *e, ah_est_hist_t *h, const ah_est_params_t *p)
{
    double x0[AH_EST_N], pp[3], q[4], f[3];
    int k;
    memset(x0, 0, sizeof(x0));
    truth(0.0, pp, q, f);
    for (k = 0; k < 3; ++k) {
        x0[AH_EST_POS + k] = pp[k];
        x0[AH_EST_VEL + k] = 0.0;
    }
    x0[AH_EST_VEL + 0] = 0.4 * 1.1;
    x0[AH_EST_VEL + 1] = 0.3 * 0.7;
    x0[AH_EST_VEL + 2] = 0.2 * 1.6;
    AH_CHECK(ah_est_init(e, p, q, x0, NULL) == AH_OK);
    ah_est_hist_init(h, 0.002);
}

/* the attitude angle between two filters [rad] */
static double att_diff(const ah_est_t *a, const ah_est_t *b)
{
    double c[4], d[4], rv[3];
    ah_quat_conj(a->q, c);
    ah_quat_mul(c, b->q, d);
    ah_quat_to_rotvec(d, rv);
    return sqrt(rv[0] * rv[0] + rv[1] * rv[1] + rv[2] * rv[2]);
}

static double vec_diff(const ah_est_t *a, const ah_est_t *b, int off)
{
    double s = 0.0;
    int k;
    for (k = 0; k < 3; ++k) s += (a->x[off + k] - b->x[off + k]) * (a->x[off + k] - b->x[off + k]);
    return sqrt(s);
}

static void fly(int lat)
{
    ah_vehicle_t v;
    ah_est_params_t p;
    ah_rng_t rng;
    int k, n = 0, fused_naive = 0;
    double sg, sa;
    ah_test_spec_vehicle(&v);
    ah_est_default_params(&v, &p);
    sg = p.gyro_noise_density / sqrt(DT);
    sa = p.accel_noise_density / sqrt(DT);
    start(&ref, &h_ref, &p);
    start(&dly, &h_dly, &p);
    start(&naive, &h_naive, &p);
    ah_rng_seed(&rng, 7);
    for (k = 0; k < STEPS; ++k) {
        double t = k * DT, pt[3], qt[4], f[3], g[3], a[3], qn[4], rv[3];
        int i;
        truth(t, pt, qt, f);
        for (i = 0; i < 3; ++i) {
            g[i] = W_B[i] + BIAS_G[i] + sg * ah_rng_normal(&rng);
            a[i] = f[i] + sa * ah_rng_normal(&rng);
        }
        AH_CHECK(ah_est_predict_hist(&ref, &p, &h_ref, g, a, DT) == AH_OK);
        AH_CHECK(ah_est_predict_hist(&dly, &p, &h_dly, g, a, DT) == AH_OK);
        AH_CHECK(ah_est_predict_hist(&naive, &p, &h_naive, g, a, DT) == AH_OK);
        /* the filters now stand at t + DT: a frame exposed then */
        if ((k + 1) % CAM_EVERY == 0 && k + 1 + lat < STEPS) {
            truth(t + DT, pt, qt, f);
            for (i = 0; i < 3; ++i) {
                frame_p[n][i] = pt[i] + 0.003 * ah_rng_normal(&rng);
                rv[i] = 0.002 * ah_rng_normal(&rng);
            }
            ah_quat_from_rotvec(rv, qn);
            ah_quat_mul(qt, qn, frame_q[n]);
            AH_CHECK(ah_est_update_body_pose_at(&ref, &p, &h_ref, frame_p[n], frame_q[n], 0.0) == AH_OK);
            ++n;
        }
        /* ... and the frame exposed lat steps ago arrives */
        if (k + 1 - lat > 0 && (k + 1 - lat) % CAM_EVERY == 0 && (k + 1 - lat) / CAM_EVERY - 1 < n) {
            const int j = (k + 1 - lat) / CAM_EVERY - 1;
            AH_CHECK(ah_est_update_body_pose_at(&dly, &p, &h_dly, frame_p[j], frame_q[j], lat * DT) == AH_OK);
            fused_naive += ah_est_update_body_pose_at(&naive, &p, &h_naive, frame_p[j], frame_q[j], 0.0) == AH_OK;
        }
    }
    AH_CHECK(h_dly.fused == (uint32_t)n && h_dly.late == 0);
    {
        const double dp = vec_diff(&dly, &ref, AH_EST_POS), dv = vec_diff(&dly, &ref, AH_EST_VEL);
        const double da = att_diff(&dly, &ref), db = vec_diff(&dly, &ref, AH_EST_BG);
        const double np_ = vec_diff(&naive, &ref, AH_EST_POS), na = att_diff(&naive, &ref);
        double bias_err = 0.0;
        for (k = 0; k < 3; ++k) bias_err += (ref.x[AH_EST_BG + k] - BIAS_G[k]) * (ref.x[AH_EST_BG + k] - BIAS_G[k]);
        printf("  delayed fusion, latency %d ms: |dp| %.2e m |dv| %.2e m/s |datt| %.2e rad |dbg| %.2e rad/s; "
               "as if fresh (%d frames): |dp| %.2e |datt| %.2e\n",
               lat, dp, dv, da, db, fused_naive, np_, na);
        /* the reference itself found the bias (else the comparison says little) */
        AH_CHECK_NEAR(sqrt(bias_err), 0.0, 2e-3);
        /* tolerances: well below the camera's noise (3 mm, 2 mrad); the filter treats the
         * process noise over the delay as shared with the frame, which grows with T */
        AH_CHECK_NEAR(dp, 0.0, 1e-3);
        AH_CHECK_NEAR(dv, 0.0, 2e-3);
        AH_CHECK_NEAR(da, 0.0, 5e-4);
        AH_CHECK_NEAR(db, 0.0, 3e-4);
        if (lat >= 100) {
            AH_CHECK(np_ > 20.0 * dp || fused_naive < n / 2);
        }
    }
}

static void test_refusals(void)
{
    ah_vehicle_t v;
    ah_est_params_t p;
    double g[3] = {0.0, 0.0, 0.0}, a[3] = {0.0, 0.0, 9.80665}, pw[3] = {0.0, 0.0, 1.0}, q[4] = {1, 0, 0, 0};
    double x_before[AH_EST_N], q_before[4];
    int k;
    ah_test_spec_vehicle(&v);
    ah_est_default_params(&v, &p);
    start(&dly, &h_dly, &p);
    for (k = 0; k < 100; ++k) AH_CHECK(ah_est_predict_hist(&dly, &p, &h_dly, g, a, DT) == AH_OK);
    AH_CHECK_NEAR(ah_est_hist_span(&h_dly), 0.1, 1e-6); /* entries keep dt in float */
    memcpy(x_before, dly.x, sizeof(x_before));
    memcpy(q_before, dly.q, sizeof(q_before));
    /* older than the history it has (0.1 s so far) */
    AH_CHECK(ah_est_update_body_pose_at(&dly, &p, &h_dly, pw, q, 0.15) == AH_EST_LATE);
    for (k = 0; k < 400; ++k) AH_CHECK(ah_est_predict_hist(&dly, &p, &h_dly, g, a, DT) == AH_OK);
    AH_CHECK(ah_est_hist_span(&h_dly) >= 0.3);
    memcpy(x_before, dly.x, sizeof(x_before));
    memcpy(q_before, dly.q, sizeof(q_before));
    /* beyond the horizon (cam_max_age 0.3 s): 0.6 s of latency */
    AH_CHECK(ah_est_update_body_pose_at(&dly, &p, &h_dly, pw, q, 0.6) == AH_EST_LATE);
    AH_CHECK(ah_est_update_body_pose_at(&dly, &p, &h_dly, pw, q, 0.31) == AH_EST_LATE);
    /* stamped after the newest IMU sample by more than a step */
    AH_CHECK(ah_est_update_body_pose_at(&dly, &p, &h_dly, pw, q, -0.05) == AH_ERR_RANGE);
    AH_CHECK(h_dly.late == 3 && h_dly.early == 1 && h_dly.fused == 0);
    AH_CHECK(dly.stats[AH_EST_CAMERA].invalid == 4 && dly.stats[AH_EST_CAMERA].accepted == 0);
    AH_CHECK(memcmp(x_before, dly.x, sizeof(x_before)) == 0 && memcmp(q_before, dly.q, sizeof(q_before)) == 0);
    /* the same frame within the horizon is taken */
    AH_CHECK(ah_est_update_body_pose_at(&dly, &p, &h_dly, pw, q, 0.29) == AH_OK);
    AH_CHECK(h_dly.fused == 1);
}

/* The backward map of a known motion: at rest under gravity only (accelerometer reads
 * 0), p_s = p - v T + D must give D = -g T^2 / 2, Tint = T^2 / 2 (free fall). */
static void test_back_map(void)
{
    ah_vehicle_t v;
    ah_est_params_t p;
    double g[3] = {0.0, 0.0, 0.5}, a[3] = {0.0, 0.0, 0.0}, D[3], Dq[4], Tint, T = 0.2;
    int k;
    ah_test_spec_vehicle(&v);
    ah_est_default_params(&v, &p);
    start(&dly, &h_dly, &p);
    for (k = 0; k < 400; ++k) {
        a[0] = (k & 1) ? 1e-9 : -1e-9; /* bit-identical samples would read as a stuck accelerometer */
        AH_CHECK(ah_est_predict_hist(&dly, &p, &h_dly, g, a, DT) == AH_OK);
    }
    AH_CHECK(ah_est_hist_back(&h_dly, T, D, Dq, &Tint) == AH_OK);
    /* discrete sums: Tint = sum_j dt sum_{i>=j} dt = T (T + dt) / 2 */
    AH_CHECK_NEAR(Tint, T * (T + DT) / 2.0, 1e-7);
    AH_CHECK_NEAR(D[2], -9.80665 * T * (T + DT) / 2.0, 2e-5);
    /* the body turned 0.5 rad/s x 0.2 s about z (less the filter's bias estimate, ~0) */
    AH_CHECK_NEAR(2.0 * atan2(Dq[3], Dq[0]), 0.1, 2e-3);
    AH_CHECK(ah_est_hist_back(&h_dly, 0.5, D, Dq, &Tint) == AH_EST_LATE);
}

void ah_suite_est_delay(void)
{
    fly(0);
    fly(100);
    fly(200);
    fly(300);
    test_refusals();
    test_back_map();
}
