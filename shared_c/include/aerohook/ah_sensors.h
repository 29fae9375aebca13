/* ah_sensors.h — sensor models for simulation: IMU (white noise + bias random
 * walk, eqs 3.87-3.90), joint encoders (4096-count quantization, eq 3.91),
 * barometer (noise + drift), magnetometer (noise) and the marker camera (rate is
 * the caller's schedule; latency, dropouts and the thesis's fault, the marker's
 * z-axis flip of the planar-pose ambiguity, section 6.5).
 *
 * Every model is a const params struct plus, where it drifts, a caller-owned
 * state struct; randomness comes from the caller's ah_rng_t. */
#ifndef AH_SENSORS_H
#define AH_SENSORS_H

#include "aerohook/ah_common.h"
#include "aerohook/ah_params.h"
#include "aerohook/ah_rng.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double gyro_noise_density, accel_noise_density; /* [unit/sqrt(Hz)] */
    double gyro_bias_walk, accel_bias_walk;         /* [unit/s/sqrt(Hz)] */
} ah_imu_model_t;
typedef struct {
    double b_g[3], b_a[3]; /* current biases */
} ah_imu_state_t;

typedef struct {
    double counts;      /* per revolution (4096) */
    double rate_lsb;    /* joint-rate resolution [rad/s] (XH430: 0.229 rpm) */
    double rate_sigma;  /* extra white noise on the rate [rad/s] */
} ah_enc_model_t;

typedef struct {
    double sigma;       /* white noise [m] */
    double drift_walk;  /* random walk of the datum [m/sqrt(s)] */
    double datum;       /* altitude reading at z_W = 0 [m] */
} ah_baro_model_t;

typedef struct {
    double field_W[3];  /* Earth field in {W} */
    double sigma;       /* white noise per axis (same unit) */
} ah_mag_model_t;

typedef struct {
    double pos_sigma;         /* [m] per axis */
    double att_sigma;         /* [rad] per axis (rotation-vector noise) */
    double p_drop;            /* probability that a frame is lost (motion blur, no marker) */
    double p_flip;            /* probability that the marker's z-axis flips */
    double camera_pos_B[3];   /* fixed transform {C} in {B} */
    double camera_q_BC[4];
    double marker_p_W[3];     /* marker pose in {W} */
    double marker_q_WM[4];
} ah_cam_model_t;

#define AH_CAM_DROPPED 0
#define AH_CAM_GOOD 1
#define AH_CAM_FLIPPED 2

/* Defaults from the vehicle parameters (LSM6DSOX densities, encoder counts,
 * camera transform); barometer, magnetometer and camera figures are engineering
 * estimates. */
void ah_sens_default_imu(const ah_vehicle_t *v, ah_imu_model_t *m);
void ah_sens_default_enc(const ah_vehicle_t *v, ah_enc_model_t *m);
void ah_sens_default_baro(ah_baro_model_t *m);
void ah_sens_default_mag(ah_mag_model_t *m);
void ah_sens_default_cam(const ah_vehicle_t *v, ah_cam_model_t *m);

/* One IMU sample over dt: gyro = omega_B + b_g + n_g (eq 3.87), accel = f_B + b_a +
 * n_a (eq 3.89, f_B the specific force R^T (a_W - g_W)); the biases then take one
 * random-walk step (eqs 3.88, 3.90). */
void ah_sens_imu(const ah_imu_model_t *m, ah_imu_state_t *s, ah_rng_t *r, const double omega_B[3],
                 const double f_B[3], double dt, double gyro[3], double accel[3]);
/* Quantized encoder angles and rates (eq 3.91). */
void ah_sens_encoders(const ah_enc_model_t *m, ah_rng_t *r, const double theta[2], const double theta_dot[2],
                      double theta_m[2], double theta_dot_m[2]);
/* Barometric altitude; *drift is the model's state, stepped over dt. */
double ah_sens_baro(const ah_baro_model_t *m, double *drift, ah_rng_t *r, double z_W, double dt);
/* Field in {B}: R(q)^T field_W + noise. */
void ah_sens_mag(const ah_mag_model_t *m, ah_rng_t *r, const double q_WB[4], double m_B[3]);
/* Camera pose in {W} seen through the marker: returns AH_CAM_DROPPED (outputs
 * untouched), AH_CAM_GOOD or AH_CAM_FLIPPED (the marker's pose in the camera is
 * rotated by pi about its own x axis, so its z axis points the other way; the
 * camera pose computed back from it is off in attitude and position). */
int ah_sens_camera(const ah_cam_model_t *m, ah_rng_t *r, const double p_W[3], const double q_WB[4],
                   double p_WC[3], double q_WC[4]);

#ifdef __cplusplus
}
#endif
#endif /* AH_SENSORS_H */
