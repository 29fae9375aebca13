/* app_api.h — extern "C" lockstep surface of the whole flight application in the
 * firmware host library (app_api.cpp). aerohook.sim.sitl reads this header itself
 * (aerohook.fwlib.header_cdef): keep it plain C. */
#pragma once

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double xi[9], nu[8], pos_std[3], att_std[3];
    double throttle_ctrl[4];   // controller output [%]
    float throttle_cmd[4];     // sent to the ESC module [%] (0 when disarmed)
    float pulse_us[4];         // ESC module pulse
    double joint_torque_cmd[2];
    double joint_pos[2], joint_vel[2];  // from the XH430 chain (encoders)
    double q_des[4];
    double joint_ref[2];       // the arm trajectory's reference angle [rad]
    int32_t armed, converged, airborne, mode, failsafe, esc_forced_min, chain_phase, imu_source, mag_source,
        baro_source;
    uint32_t est_faults;
    uint32_t passes, imu_samples, predicts, predict_rejected, control_steps, control_errors, mag_updates,
        baro_updates, camera_updates, encoder_updates, est_gated, est_invalid, late_passes;
    uint32_t imu_failovers, mag_failovers, baro_failovers, dxl_cycles, dxl_timeouts;
    uint32_t est_accepted[5], est_rejected[5];
    uint32_t now_us;
    int32_t fs_action, ld_landed, descent_source;  /* failsafe action, land detector, descent's attitude source */
    /* camera frames refused before the estimator (older than the delayed-fusion horizon, stamped in the
     * future, unstamped on a synchronised link) and fused at their exposure time; IMU change-overs */
    uint32_t cam_late, cam_early, cam_unstamped, cam_delayed, imu_switches, est_relocks;
    int32_t lsm_stuck, mpu_stuck;
    int32_t est_pending;  /* IMU samples in the estimator's accumulator, not yet time-updated */
} ah_app_diag_t;

int ah_app_create(uint32_t now_us, int reset_cause);
/* Runs the scheduler for us of sim time. After an accepted reboot command, once the
 * caller has taken every byte the links sent (the ACK), it rebuilds the application
 * first, as a software reset over the same parameter storage. */
uint32_t ah_app_advance(uint32_t us);
/* Reboots done by ah_app_advance since the storage was last cleared. */
uint32_t ah_app_reboots(void);
/* The parameter storage (the Teensy's EEPROM; it outlives the application) back to
 * blank: the next ah_app_create starts from the defaults. */
void ah_app_storage_clear(void);
/* The parameter storage's bytes (the EEPROM image): copies up to cap into out and returns
 * the image size; set copies n bytes in (the rest blank) and returns 0, -1 when too long.
 * A new instance can take over what an earlier one saved. */
size_t ah_app_storage_image(uint8_t *out, size_t cap);
int ah_app_storage_set_image(const uint8_t *data, size_t n);
int ah_app_set_setpoint(const double p[3], double yaw);
int ah_app_set_joint_target(const double th[2]);
void ah_app_set_battery(double volts);
void ah_app_set_state_source(int src);
void ah_app_set_external_state(const double xi[9], const double nu[8]);
void ah_app_diag(ah_app_diag_t *o);
size_t ah_app_link_feed(int link, const uint8_t *data, size_t n);
size_t ah_app_link_take_tx(int link, uint8_t *out, size_t cap);
size_t ah_app_dxl_take_wire(uint8_t *out, size_t cap);
size_t ah_app_dxl_push_rx(const uint8_t *data, size_t n, uint32_t start_us);
uint32_t ah_app_dxl_baud(void);
float ah_app_pwm_pulse_us(int ch);
float ah_app_pwm_frequency_hz(int ch);
int ah_app_set_feedforward(int ff_bits);

/* The flight configuration the parameters produced (FlightApp::apply_params): the
 * tuned fields of the controller, allocation, estimator and LAND mode, SI units. */
typedef struct {
    double att_p[3], rate_p[3], rate_i[3], rate_d[3], rate_max[3], pos_p[3], vel_p[3], vel_i[3];
    double vel_max_xy, vel_max_z, acc_max_xy, tilt_max, thrust_max;  /* tilt [rad], thrust [N] */
    double jnt_kp[2], jnt_kd[2], jnt_ki[2], jnt_vel_max[2], jnt_acc_max[2];
    double u_min, u_max;        /* allocation throttle range [%] */
    double cam_pos_sigma;       /* estimator camera position noise [m] */
    double cam_att_sigma;       /* estimator camera attitude noise [rad] */
    double land_speed;          /* [m/s] */
    double mission_land_speed;  /* the mission's Land / AbortLand descent [m/s] (LAND_SPEED too) */
    int32_t ff;                 /* AH_UAM_FF_* bits */
} ah_app_flight_config_t;
/* 0 when no application exists (o zeroed) */
int ah_app_flight_config(ah_app_flight_config_t *o);

#ifdef __cplusplus
}
#endif
