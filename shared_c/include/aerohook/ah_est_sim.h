/* ah_est_sim.h — "fly N steps": the sensor models of ah_sensors.h sampled along a
 * given truth trajectory and fed through the estimator, in C, so that Monte Carlo
 * tests and benchmarks do not pay Python's per-call overhead.
 *
 * Truth: n rows of AH_SIM_TRUTH_COLS doubles at the IMU period dt:
 * p_W (3), q_WB (4), v_W (3), theta (2), theta_dot (2), omega_B (3), f_B (3, the
 * specific force R^T (a_W - g_W)). sched[k] holds AH_SIM_* bits saying which
 * sensors sample at step k and which faults are injected there. */
#ifndef AH_EST_SIM_H
#define AH_EST_SIM_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_est.h"
#include "aerohook/ah_rng.h"
#include "aerohook/ah_sensors.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AH_SIM_TRUTH_COLS 20
#define AH_SIM_ENC 1          /* encoders sample */
#define AH_SIM_BARO 2         /* barometer samples */
#define AH_SIM_MAG 4          /* magnetometer samples */
#define AH_SIM_CAM 8          /* the camera captures a frame */
#define AH_SIM_NAN_GYRO 16    /* fault: the gyro sample is NaN */
#define AH_SIM_STUCK_ACCEL 32 /* fault: the accelerometer repeats its last output */
#define AH_SIM_CAM_OFFSET 64  /* fault: this frame's position is off by cam_offset */
#define AH_SIM_QUEUE 8        /* camera frames in flight (latency) */

/* events[k] bits (one int per step) */
#define AH_SIM_EV_CAM_ACCEPTED 1
#define AH_SIM_EV_CAM_GATED 2
#define AH_SIM_EV_CAM_INVALID 4
#define AH_SIM_EV_CAM_DROPPED 8
#define AH_SIM_EV_CAM_FLIPPED 16
#define AH_SIM_EV_IMU_REJECTED 32
#define AH_SIM_EV_ACCEL_STUCK 64
#define AH_SIM_EV_MEAS_GATED 128 /* an encoder / baro / mag sample was gated */
#define AH_SIM_EV_CAM_TIMEOUT 256 /* no camera frame accepted for cam_timeout */

typedef struct {
    ah_imu_model_t imu;
    ah_enc_model_t enc;
    ah_baro_model_t baro;
    ah_mag_model_t mag;
    ah_cam_model_t cam;
    ah_imu_state_t imu_state;  /* true IMU biases (start values set by the caller) */
    double baro_drift;
    double dt;                 /* IMU period [s] */
    int cam_latency_steps;     /* a frame reaches the filter this many steps after capture */
    double cam_offset[3];      /* added to frames flagged AH_SIM_CAM_OFFSET [m] */
    /* internal: frames in flight, last accelerometer output, dt since the last accepted predict */
    int queue_len;
    int queue_step[AH_SIM_QUEUE];
    int queue_code[AH_SIM_QUEUE];
    double queue_p[AH_SIM_QUEUE * 3];
    double queue_q[AH_SIM_QUEUE * 4];
    double accel_hold[3];
    double dt_pending;
} ah_sim_t;

/* Default sensor models for the vehicle, biases zero, no latency. */
void ah_sim_default(const ah_vehicle_t *v, double dt, ah_sim_t *s);
/* Runs steps k = 0 .. n-2: IMU sample from truth[k], predict to t_{k+1}, then the
 * sensors scheduled at k+1. Every rec_every steps (k+1 = rec_every, 2 rec_every, ...)
 * it writes the estimation error (19, filter error coordinates) to err and its
 * NEES to nees (either may be NULL); events (n ints, may be NULL) gets AH_SIM_EV_*
 * bits per step. Returns the number of records written, or a negative status. */
int ah_sim_run(ah_sim_t *s, ah_est_t *e, const ah_est_params_t *p, ah_rng_t *r, const double *truth,
               const uint8_t *sched, int n, int rec_every, double *err, double *nees, int32_t *events);

#ifdef __cplusplus
}
#endif
#endif /* AH_EST_SIM_H */
