// mavlink_api.h — extern "C" surface of the firmware's MAVLink layer for Python
// (host/aerohook/fw_mavlink.py): a Node on in-memory links and an in-memory parameter
// store, driven with simulated time; plain C structs for the vehicle inputs and the
// node's outputs. The context lives in caller memory (ah_mavtest_size()).
#pragma once

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint32_t sensors_present, sensors_enabled, sensors_healthy;
    int32_t est_converged, est_diverged, camera_fused;
    double q[4], omega[3], pos[3], vel[3], pos_std[3], att_std[3], innovation_ratio;
    int32_t batt_valid;
    double batt_v, batt_a;
    int32_t batt_pct;
    double accel[3], gyro[3], mag[3], imu_temp_c, pressure_hpa, baro_temp_c;
    double joint_pos[2], joint_vel[2], joint_effort[2];
    uint16_t esc_us[4];
    double throttle_pct;
    int32_t airborne;
    int32_t imu_lost, imu_stuck, attitude_limit, servo_lost;  /* the application's monitors (SafetyInputs) */
} ah_mavtest_inputs_t;

typedef struct {
    int32_t armed, mode, pilot_mode, reboot_requested;
    double joint_target[2], joint_speed;
    int32_t sp_valid;
    double sp_pos[3], sp_vel[3], sp_yaw;
    int32_t cam_fresh;
    uint64_t cam_time_us;
    double cam_pos[3], cam_q[4], cam_pos_var[3];
    int32_t hil_fresh, hil_joints_fresh;
    uint64_t hil_time_us;
    uint32_t hil_fields;
    double hil_accel[3], hil_gyro[3], hil_mag[3], hil_pressure_hpa, hil_temp_c;
    double hil_joint_pos[2], hil_joint_vel[2], hil_joint_effort[2];
    uint32_t failsafe;
} ah_mavtest_outputs_t;

typedef struct {
    uint32_t tx_bytes, tx_frames, tx_overflows, tx_deferred, text_dropped, rx_frames, rx_bad_crc, rx_bad_signature,
        rx_refused, hb_max_gap_us, budget_bytes_per_s, signing;
    uint32_t line_baud;  // the line rate the node set on the link (RADIO_BAUD / COMP_BAUD), 0 if none
} ah_mavtest_counters_t;

size_t ah_mavtest_size(void);
// kinds[i]: 0 radio, 1 USB, 2 companion. tx_space[i]: transmit buffer of link i
// (0 = unlimited). Returns the parameter load result (0 = loaded from the store).
int ah_mavtest_init(void *ctx, int n_links, const int *kinds, const uint32_t *tx_space, uint32_t now_us);
// Re-initialise the node on the same store and links (a reboot).
int ah_mavtest_reboot(void *ctx, uint32_t now_us);
void ah_mavtest_set_inputs(void *ctx, const ah_mavtest_inputs_t *in);
int ah_mavtest_feed(void *ctx, int link, const uint8_t *bytes, size_t n);
void ah_mavtest_update(void *ctx, uint32_t now_us);
// Transmitted bytes since the last call (frees the link's transmit buffer).
size_t ah_mavtest_take_tx(void *ctx, int link, uint8_t *out, size_t cap);
void ah_mavtest_outputs(const void *ctx, ah_mavtest_outputs_t *out);
void ah_mavtest_clear_fresh(void *ctx);
void ah_mavtest_counters(const void *ctx, int link, ah_mavtest_counters_t *out);
void ah_mavtest_send_hil(void *ctx, uint64_t time_usec, const float controls[16]);
// The parameter store's bytes (to inspect or corrupt) and its size.
uint8_t *ah_mavtest_storage(void *ctx, size_t *n);
float ah_mavtest_param(const void *ctx, const char *name);
// The pure failsafe machine: cfg = {hold_s, land_s, batt_low_v, est_ratio};
// in = {now_us, gcs_seen, gcs_last_us, armed, airborne, batt_valid, batt_v, diverged, ratio}.
// Returns the action (0 none, 1 hold, 2 land, 3 disarm); *state carries the cause bits.
int ah_mavtest_failsafe(uint8_t *state, const double cfg[4], const double in[9], uint8_t *raised, uint8_t *cleared);

// The whole failsafe machine (failsafe.h): config, inputs, state in; action, state,
// raised / cleared bits and arm_safe out. Returns the action (FailsafeAction).
typedef struct {
    uint32_t gcs_hold_us, gcs_land_us, cam_hold_us, cam_land_us, fence_hold_us;
    float batt_low_v;
    double est_ratio_max;
    uint32_t now_us, gcs_last_us, cam_last_us;
    int32_t gcs_seen, armed, landed, batt_valid, est_diverged, imu_lost, imu_stuck, attitude_limit, cam_seen,
        servo_lost, fence_breach;
    float batt_v;
    double est_ratio;
    uint16_t state, raised, cleared;
    uint32_t fence_since_us;
    int32_t arm_safe, action;
} ah_mavtest_fs_t;
int ah_mavtest_failsafe_ext(ah_mavtest_fs_t *f);

#ifdef __cplusplus
}
#endif
