/* safety_api.h — the failsafe monitors, the land detector and the levelled descent
 * (firmware/src/safety) one call at a time, for tests: each object lives in memory
 * the caller allocates (ah_safety_sizes), so nothing here is global. */
#pragma once

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    size_t monitor, land, descent;
} ah_safety_sizes_t;
void ah_safety_sizes(ah_safety_sizes_t *out);

/* SensorMonitor: cfg = {imu_timeout_us, stuck_us, rate_max [rad/s], tilt_max [rad], servo_timeout_us} */
void ah_safety_monitor_reset(void *m, uint32_t now_us);
/* returns bits: 1 imu_lost, 2 imu_stuck, 4 attitude_limit, 8 servo_lost */
int ah_safety_monitor_imu(void *m, const double cfg[5], uint32_t now_us, int fresh, const double gyro[3],
                          const double accel[3]);

typedef struct {
    double still_s, dt, thrust_frac, cam_z, cam_age_s;
    int32_t armed, level_descent, cam_fresh, imu_ok;
    double accel[3], gyro[3];
    int32_t baro_fresh;
    double baro_z, baro_age_s;  /* pressure altitude [m]; a zeroed struct has no barometer (age 0 + !fresh) */
} ah_safety_land_in_t;
void ah_safety_land_reset(void *d);
/* returns bits: 1 landed, 2 touchdown, 4 descent seen; *vz the camera sink rate */
int ah_safety_land_update(void *d, const ah_safety_land_in_t *in, double *vz);

typedef struct {
    double sink_speed, dt, u_hover[4], cam_q[4], cam_age_s, gyro[3], vz, vxy[2];
    int32_t cam_fresh, gyro_ok, landed, touchdown, vz_ok;
    int32_t last_valid, hurry;  /* the last good estimate below; the no-source fast profile */
    double last_q[4], last_w[3], last_bg[3], h_ground;  /* with hurry: height above the ground (< 0 unknown) */
} ah_safety_descent_in_t;
void ah_safety_descent_reset(void *s);
/* throttles [%] into u; returns the attitude source (0 none, 1 camera + gyro, 2 camera, 3 model, 4 gyro) */
int ah_safety_descent_step(void *s, const ah_safety_descent_in_t *in, float u[4]);

#ifdef __cplusplus
}
#endif
