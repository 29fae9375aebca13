/* ah_est.h — the UAM state estimator: the unscented quaternion estimator (USQUE)
 * of thesis section 5.2, extended to the 19 error states of eq 5.35, made robust
 * to the faults of the thesis's experiment 6.5.
 *
 * Layout follows crazyflie's kalman_core: one data struct (ah_est_t: state,
 * covariance, statistics and the scratch space of the unscented transform, so
 * nothing allocates), one params struct (ah_est_params_t, filled from the vehicle
 * parameters by ah_est_default_params) and free functions. Each measurement model
 * is its own source file (ah_est_camera.c, ah_est_encoders.c, ah_est_baro.c,
 * ah_est_mag.c); the scaled unscented transform is the reusable module ah_ut.h.
 *
 * Error state (eq 5.35, order fixed here): [dtheta (3, generalized Rodrigues
 * parameters of the body-frame attitude error, q = q_hat (x) dq, eqs 5.20-5.22),
 * p_W (3), v_W (3), theta (2), theta_dot (2), b_a (3), b_g (3)] = 19 numbers.
 * Between calls the attitude error is zero: every call ends with the USQUE reset
 * (eq 5.30), folding it into q.
 *
 * Square root of eq 5.8: the Cholesky factor of P with the states ordered
 * [attitude, b_g, b_a, v, p, theta, theta_dot] (any square root is valid; this one
 * puts the inputs the time update depends on nonlinearly first, attitude and the
 * gyro bias before the accelerometer bias). The predict then evaluates the nonlinear
 * part of eqs 5.34 at the 19 sigma points that move those inputs (the 6 of the b_a
 * columns only through the velocity) and takes the UT moments of the linear part in
 * closed form: the same numbers as the 39-point transform, at half the cost. It
 * factors only the 9 columns those points use; all of P is factored (checked positive
 * definite, repaired when not) on every 8th time update, when a diagonal entry is not
 * positive, and at every camera frame. The magnetometer, which sees the attitude
 * alone, likewise needs 7 points, and the camera the 31 of the body's 15 columns (the
 * joints come last, so the last 4 columns move them alone). Linear
 * measurements (encoders, barometer) use the Kalman update the UT reduces to for a
 * linear h.
 *
 * IMU rate and predict rate: ah_est_imu_add takes each IMU sample (its checks, the
 * stuck-accelerometer detector and the bias-corrected rate run per sample) and
 * accumulates it into a delta angle and delta velocity with their coning and
 * sculling terms, kept as functions of the biases so that every sigma point gets its
 * own exactly; ah_est_time_update runs the unscented time update over what was
 * accumulated. ah_est_predict is the two at once (one sample, one time update).
 *
 * Return codes: AH_OK (measurement applied), AH_EST_GATED (> 0: failed its
 * chi-square gate, counted, not applied), AH_EST_DEFERRED (> 0: barometer still
 * setting its datum) or a negative ah_status_t (input rejected: AH_ERR_NONFINITE,
 * AH_ERR_RANGE, AH_ERR_SINGULAR, AH_ERR_ARG; counted). On anything but AH_OK the
 * estimate is exactly as it was (a covariance repair, reported in faults, aside). */
#ifndef AH_EST_H
#define AH_EST_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_params.h"
#include "aerohook/ah_ut.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AH_EST_N 19     /* error-state dimension, eq 5.35 */
#define AH_EST_NSIG 39  /* 2 N + 1 sigma points */
/* offsets into the error state */
#define AH_EST_ATT 0
#define AH_EST_POS 3
#define AH_EST_VEL 6
#define AH_EST_TH 9
#define AH_EST_THD 11
#define AH_EST_BA 13
#define AH_EST_BG 16
#define AH_EST_MEAS_MAX 6 /* largest measurement (camera pose) */

#define AH_EST_GATED 1    /* return code: measurement rejected by its chi-square gate */
#define AH_EST_DEFERRED 2 /* return code: barometer waits for a known height to set its datum */

/* sensors, index into ah_est_t.stats */
#define AH_EST_IMU 0
#define AH_EST_CAMERA 1
#define AH_EST_ENCODERS 2
#define AH_EST_BARO 3
#define AH_EST_MAG 4
#define AH_EST_NUM_SENSORS 5

/* fault bits, sticky in ah_est_t.faults until cleared by the caller */
#define AH_EST_FAULT_IMU_INPUT 1     /* an IMU sample was non-finite or absurd and dropped */
#define AH_EST_FAULT_ACCEL_STUCK 2   /* accelerometer frozen: velocity propagated without it */
#define AH_EST_FAULT_GATED 4         /* a measurement failed its chi-square gate */
#define AH_EST_FAULT_MEAS_INPUT 8    /* a measurement was non-finite or absurd and dropped */
#define AH_EST_FAULT_COV_REPAIRED 16 /* P lost positive definiteness and was repaired */
#define AH_EST_FAULT_NUMERIC 32      /* a step produced non-finite numbers and was undone */
#define AH_EST_FAULT_CAM_RELOCK 64   /* camera gated cam_relock_frames times running: attitude,
                                        velocity and gyro bias re-opened, the frame fused */
#define AH_EST_FAULT_CAM_TIMEOUT 128 /* no camera frame accepted for cam_timeout seconds */

typedef struct {
    /* scaled unscented transform, eqs 5.9-5.10 */
    double ut_alpha, ut_beta, ut_kappa;
    /* generalized Rodrigues parameters, eqs 5.21-5.22 (a = 1, f = 4: modified RP x 4) */
    double grp_a, grp_f;
    double gravity;               /* |g| [m/s^2], g_W = [0, 0, -gravity] */

    /* process noise, eqs 3.87-3.90 (continuous densities) */
    double gyro_noise_density;    /* [rad/s/sqrt(Hz)] */
    double accel_noise_density;   /* [m/s^2/sqrt(Hz)] */
    double gyro_bias_walk;        /* [rad/s^2/sqrt(Hz)] */
    double accel_bias_walk;       /* [m/s^3/sqrt(Hz)] */
    double joint_rate_walk;       /* theta_dot random walk (eq 5.34e has no input) [rad/s^2/sqrt(Hz)] */
    double stuck_accel_walk;      /* velocity random walk while the accelerometer is stuck [m/s^2/sqrt(Hz)] */
    int stuck_samples;            /* bit-identical accelerometer samples that mean "stuck" */
    int predict_div;              /* IMU samples per time update for the caller's scheduler (the
                                     flight application: also at every control step) [>= 1] */

    /* camera pose (eqs 5.28-5.29): fixed transform {C} -> {B} */
    double camera_pos_B[3];
    double camera_q_BC[4];
    double cam_pos_sigma;         /* [m] */
    double cam_att_sigma;         /* [rad] */
    int cam_latency_comp;         /* 1: predict the measurement at t - age */
    double cam_max_age;           /* frames older than this are rejected [s] */
    double cam_timeout;           /* camera outage reported after this long [s] (0 = never) */
    int cam_relock_frames;        /* consecutive gated frames after which the filter, not the
                                     camera, is presumed lost and P is re-opened (0 = never) */
    double relock_sigma[3];       /* attitude [rad], position floor [m] (used only when the frame's
                                     position innovation fails on its own), velocity [m/s] then */
    double relock_bias_sigma;     /* gyro bias then [rad/s] */

    double enc_theta_sigma;       /* eq 3.91 [rad] */
    double enc_rate_sigma;        /* [rad/s] */
    double baro_sigma;            /* [m] */
    double baro_ref_sigma;        /* the datum is set once p_z is known to this [m] */
    int baro_ref_samples;         /* ... as the mean of this many samples (one is 0.1 m noisy) */
    double mag_heading_sigma;     /* [rad] */
    double mag_ref_W[3];          /* Earth field direction in {W} (only its heading is used) */

    /* chi-square gates on the normalized innovation squared; gating = 0 turns
     * every gate off (the thesis's filter) */
    int gating;
    double gate_camera, gate_encoders, gate_baro, gate_mag;

    /* physical ranges: biases are clamped, inputs outside are rejected */
    double accel_bias_max, gyro_bias_max;
    double gyro_max, accel_max, dt_max;
    double pos_max, joint_lo[2], joint_hi[2], joint_rate_max, alt_max;
} ah_est_params_t;

typedef struct {
    uint32_t accepted;   /* applied */
    uint32_t gated;      /* rejected by the chi-square gate */
    uint32_t invalid;    /* rejected as non-finite / absurd input */
    double last_nis;     /* normalized innovation squared of the last valid sample */
} ah_est_sensor_stats_t;

/* IMU samples taken since the last time update, as sums over samples n (rate
 * increment alpha_n = gyro dt_n, specific-force increment ups_n = accel dt_n, the
 * latter zero while the accelerometer is unusable, s_n = dt_n then, else 0) from
 * which the bias-corrected delta angle and delta velocity of any bias pair follow
 * (ah_est_predict.c). */
typedef struct {
    int n;            /* samples */
    double T, Ts;     /* sum dt_n, sum s_n [s] */
    double A[3];      /* sum alpha_n [rad] */
    double Cc[3];     /* sum_{j<n} alpha_j x alpha_n (coning) */
    double M[3];      /* sum_{j<n} (dt_j alpha_n - dt_n alpha_j): the gyro bias in the coning term */
    double U[3];      /* sum ups_n [m/s] */
    double Sau[3];    /* sum_n (sum_{j<n} alpha_j + alpha_n / 2) x ups_n (rotation + sculling) */
    double Vt[3];     /* sum_n (sum_{j<n} dt_j + dt_n / 2) ups_n */
    double As[3];     /* sum_n s_n (sum_{j<n} alpha_j + alpha_n / 2) */
    double c;         /* sum_n s_n (sum_{j<n} dt_j + dt_n / 2) */
} ah_est_imu_acc_t;

typedef struct {
    double q[4];                      /* attitude, body -> world */
    double x[AH_EST_N];               /* error-state mean (x[0..2] zero between calls) */
    double P[AH_EST_N * AH_EST_N];    /* error-state covariance, row-major */
    double omega_hat[3];              /* last bias-corrected body rate (latency compensation) */
    double time;                      /* sum of accepted predict dt [s] */
    double accel_last[3];
    int accel_same;                   /* consecutive bit-identical accelerometer samples */
    int accel_stuck;
    double baro_ref;                  /* barometer altitude minus p_z at the reference reset */
    int baro_ref_set;
    int baro_ref_count;               /* samples averaged into baro_ref so far */
    int cam_gated_run;                /* consecutive gated camera frames */
    int cam_agree_run;                /* ... of which the last ones agree with each other (relock) */
    double cam_gated_dq[4];           /* the last gated frame's attitude innovation q^-1 (x) q_meas */
    double camera_time;               /* e->time of the last accepted camera frame */
    uint32_t faults;                  /* AH_EST_FAULT_* bits */
    uint32_t cov_repairs;
    uint32_t relocks;                 /* camera relocks (AH_EST_FAULT_CAM_RELOCK events) */
    ah_est_sensor_stats_t stats[AH_EST_NUM_SENSORS];
    ah_est_imu_acc_t acc;             /* IMU samples not yet in a time update */
    ah_ut_weights_t w;
    /* scratch of the unscented transform: kept here so nothing allocates */
    double chi[AH_EST_NSIG * AH_EST_N];
    double ysig[AH_EST_NSIG * AH_EST_N];
    double qsig[AH_EST_NSIG * 4];
    double L[AH_EST_N * AH_EST_N];
} ah_est_t;

/* Defaults from the vehicle parameters (IMU densities, camera transform, joint
 * limits, gravity) plus the estimator's own tuning. */
void ah_est_default_params(const ah_vehicle_t *v, ah_est_params_t *p);
/* Start at attitude q0, nominal state x0 (19 numbers in error-state order, the
 * attitude part ignored; NULL = zeros) and covariance P0 (19 x 19; NULL = a
 * default diagonal). AH_ERR_ARG for bad UT parameters, AH_ERR_NOT_PD for P0. */
int ah_est_init(ah_est_t *e, const ah_est_params_t *p, const double q0[4], const double *x0, const double *P0);
/* One IMU sample (dt: the time since the last ACCEPTED sample) into the accumulator:
 * range and finiteness checks, the stuck-accelerometer detector and omega_hat run
 * here. AH_OK when accumulated, else rejected (counted) and nothing changes. */
int ah_est_imu_add(ah_est_t *e, const ah_est_params_t *p, const double gyro_B[3], const double accel_B[3], double dt);
/* IMU-driven time update over the accumulated samples, eqs 5.25-5.27 and 5.34a-g,
 * process noise eq 5.14; AH_OK and nothing done when none are pending. The samples
 * are consumed whatever the outcome. */
int ah_est_time_update(ah_est_t *e, const ah_est_params_t *p);
/* ah_est_imu_add, then ah_est_time_update: one sample, one time update. */
int ah_est_predict(ah_est_t *e, const ah_est_params_t *p, const double gyro_B[3], const double accel_B[3], double dt);
/* Camera: pose of the camera {C} in {W} (position, q_WC), taken age seconds ago. */
int ah_est_update_camera(ah_est_t *e, const ah_est_params_t *p, const double p_WC[3], const double q_WC[4], double age);
/* Body pose in {W} (a camera pose already moved to {B}): converted with the fixed
 * transform and passed to ah_est_update_camera. */
int ah_est_update_body_pose(ah_est_t *e, const ah_est_params_t *p, const double p_W[3], const double q_WB[4], double age);
/* Joint encoders, eq 3.91: theta and theta_dot. */
int ah_est_update_encoders(ah_est_t *e, const ah_est_params_t *p, const double theta[2], const double theta_dot[2]);
/* Barometric altitude [m] (any datum). After init or ah_est_baro_reset, the mean
 * of alt - p_z over the first baro_ref_samples samples taken while sqrt(P_zz) <=
 * baro_ref_sigma sets the datum; until it is set samples return AH_EST_DEFERRED
 * and are not applied. */
int ah_est_update_baro(ah_est_t *e, const ah_est_params_t *p, double alt);
void ah_est_baro_reset(ah_est_t *e);
/* Magnetometer (any unit): heading from the field measured in {B}. */
int ah_est_update_mag(ah_est_t *e, const ah_est_params_t *p, const double m_B[3]);
/* Normalized estimation error squared of a true state (q_true, x_true with the
 * attitude part ignored): e^T P^-1 e in the filter's error coordinates. Negative
 * status on failure, else AH_OK with *nees set; err (19) receives the error. */
int ah_est_nees(const ah_est_t *e, const ah_est_params_t *p, const double q_true[4], const double *x_true,
                double *err, double *nees);

#ifdef __cplusplus
}
#endif
#endif /* AH_EST_H */
