// flight_app.h — the flight application: every firmware module wired into one
// deterministic scheduler with injected time (hal::micros()).
//
// Tasks and their periods (AppRates):
//   1 kHz   sensor hub (active IMU every pass; standby IMU, magnetometers and
//           barometers round-robin) -> estimator predict (ah_est_predict)
//   100 Hz  magnetometer heading update (when the hub has a fresh sample)
//   50 Hz   barometer altitude update (idem)
//   500 Hz  UAM controller (ah_uam_step) -> ESC throttles + joint torques
//   200 Hz  XH430 chain (sync-write goal current, sync-read present state; the chain
//           keeps its own period, the app polls it every pass) -> encoder update
//   every pass: camera pose from VISION_POSITION_ESTIMATE (when one arrived),
//           MAVLink node (telemetry, commands, failsafes), ESC output update.
// Arming is the MAVLink node's decision (pre-arm checks included); the ESC module
// holds the motors at the minimum pulse whenever it is not armed.
// The flight tunables of params.toml (controller gains, UAM_FF, EST_CAM_*,
// LAND_SPEED, ESC_THR_MIN / MAX) are the node's parameters: apply_params() copies
// them into the controller, estimator and allocation at the end of setup (values
// loaded from storage) and whenever the node accepted a new value (PARAM_SET).
//
// Everything is a member (no heap); the HAL objects are injected (AppIo) so the
// same code runs on the Teensy and in the lockstep host simulation.
#pragma once

#include <cstdint>

#include "aerohook/ah_est.h"
#include "aerohook/ah_est_history.h"
#include "aerohook/ah_uam_ctrl.h"
#include "calibration/calibration.h"
#include "app/servo_bus.h"
#include "comm/byte_link.h"
#include "dynamixel/xh430_chain.h"
#include "esc/esc_output.h"
#include "app/boot_report.h"
#include "hal/i2c.h"
#include "hal/pwm.h"
#include "hal/uart.h"
#include "mavlink/node.h"
#include "safety/land_detector.h"
#include "safety/level_descent.h"
#include "safety/sensor_monitor.h"
#include "mission/mission.h"
#include "sensors/sensor_hub.h"

namespace ah::app {

// A float32 parameter as the double the C code uses: a parameter that holds the float
// rounding of the compiled-in default gives exactly that default (the default set-up
// flies bit for bit as the C structs would), any other value is taken as sent.
inline double param_value(float p, double def) { return static_cast<float>(def) == p ? def : static_cast<double>(p); }

struct AppRates {
    uint32_t imu_us = 1000;
    uint32_t control_us = 2000;
    uint32_t mag_us = 10000;
    uint32_t baro_us = 20000;
};

// The hardware the application runs on (owned by the caller, alive for the run).
struct AppIo {
    hal::I2cBus *lsm_bus = nullptr;
    hal::I2cBus *gy87_bus = nullptr;
    hal::I2cBus *lis_bus = nullptr;
    hal::I2cBus *bmp388_bus = nullptr;
    comm::ByteLink *links[mav::Node::kMaxLinks] = {};
    mav::LinkKind link_kinds[mav::Node::kMaxLinks] = {};
    int n_links = 0;
    mav::Storage *storage = nullptr;  // parameters; may be null
    esc::ResetCause reset_cause = esc::ResetCause::PowerOn;
};

struct AppConfig {
    AppRates rates;
    sensors::HubConfig hub;      // buses are taken from AppIo
    dxl::ChainConfig chain;
    esc::EscConfig esc;
    uint32_t dxl_baud = 4000000;
    int16_t dxl_de_pin = -1;
    double sea_level_pa = 101325.0;  // barometric altitude datum (the estimator re-references it)
    // estimator "converged" (pre-arm) thresholds: 1-sigma position [m] / attitude [rad]
    double converged_pos_std = 0.05;
    double converged_att_std = 0.05;
    // compiled-in LAND descent rate [m/s]; the LAND_SPEED parameter (same default)
    // replaces it at set-up and on every change
    double land_speed = 0.3;
    double airborne_height = 0.15;   // above the height at arming [m]
    mission::Config mission;         // pick-and-place rules (timeouts, tolerances, aborts)
    // the mission counts the estimate as faulty above this 1-sigma position [m]
    double mission_fault_pos_std = 0.1;
    // ... as lost (not merely degraded: the mission holds, then aborts) above this one
    double mission_lost_pos_std = 1.5;
    // power-on gyro bias (thesis 4.4): averaging window while still; arming waits for it
    uint32_t gyro_bias_window_us = 500000;
};

// Where the state the controller uses comes from.
enum class StateSource : uint8_t { Estimator = 0, External = 1 };

struct AppCounters {
    uint32_t passes = 0;         // scheduler passes
    uint32_t imu_samples = 0;    // fresh IMU samples
    uint32_t predicts = 0;       // IMU samples the estimator accepted (time updates: est stats)
    uint32_t predict_rejected = 0;
    uint32_t control_steps = 0;
    uint32_t control_errors = 0;
    uint32_t mag_updates = 0;
    uint32_t baro_updates = 0;
    uint32_t camera_updates = 0;
    uint32_t encoder_updates = 0;
    uint32_t est_gated = 0;      // measurements the estimator's gates rejected
    uint32_t est_invalid = 0;    // measurements the estimator refused as bad input
    uint32_t late_passes = 0;    // a pass started more than one IMU period late
    // camera frames refused before the estimator: exposed longer ago than the delayed-fusion
    // horizon (EST cam_max_age, 0.3 s), stamped in the future, unstamped on a link that
    // synchronised its clock (TIMESYNC: it promised stamps)
    uint32_t cam_late = 0;
    uint32_t cam_early = 0;
    uint32_t cam_unstamped = 0;
    uint32_t cam_delayed = 0;    // frames fused at their exposure time (age > one IMU step)
    uint32_t imu_switches = 0;   // IMU changes the estimator was told about (bias carried over)
};

struct AppDiag {
    double xi[AH_NQ] = {};         // state the controller used [p_W, q, theta]
    double nu[AH_NV] = {};         // [v_W, omega_B, theta_dot]
    double pos_std[3] = {};
    double att_std[3] = {};
    ah_uam_output_t ctrl = {};
    float throttle_cmd[esc::kNumMotors] = {};  // [%] sent to the ESC module
    float pulse_us[esc::kNumMotors] = {};
    double joint_torque_cmd[AH_NUM_JOINTS] = {};
    bool armed = false;
    bool converged = false;
    bool airborne = false;
    uint8_t mode = 0;
    uint16_t failsafe = 0;         // AH_FAILSAFE bits
    uint8_t fs_action = 0;         // mav::FailsafeAction
    bool ld_landed = true;         // the estimator-independent land detector
    uint8_t descent_source = 0;    // safety::AttitudeSource of the levelled descent
    uint8_t esc_forced_min = 0;
    uint8_t chain_phase = 0;
    uint32_t est_faults = 0;
    uint8_t mission_phase = 0;     // mission::Phase
    uint8_t mission_abort = 0;     // mission::Abort
    bool mission_loaded = false;   // a valid mission description is stored
    bool mission_success = false;  // the last mission ended in Done without an abort
};

class FlightApp {
public:
    // False when a module refuses its configuration (it is still safe to run: the
    // ESC outputs stay at the minimum pulse).
    bool setup(const AppIo &io, const AppConfig &cfg, uint32_t now_us);
    // Runs every task due at hal::micros() (call at least once per IMU period; a
    // call with nothing due returns at once).
    void run();
    // When the next task falls due (a scheduler may sleep until then).
    uint32_t next_due_us() const { return next_imu_us_; }

    // Position / yaw setpoint (ENU) and joint targets from the host side (an
    // on-board mission); a SET_POSITION_TARGET_LOCAL_NED that arrives later wins.
    // Non-finite values are refused (false) and change nothing.
    bool set_setpoint(const double p_W[3], double yaw, uint32_t now_us);
    bool set_joint_target(const double theta[AH_NUM_JOINTS], uint32_t now_us);
    // Battery voltage [V] (the ADC input; <= 0: not measured).
    void set_battery(double volts) { battery_v_ = volts; }
    // External state (HIL / motion capture) instead of the on-board estimator.
    void set_state_source(StateSource s) { source_ = s; }
    void set_external_state(const double xi[AH_NQ], const double nu[AH_NV]);
    // The UAM controller's inverse-dynamics feed-forwards (AH_UAM_FF_* bits; UAM_FF,
    // all on by default): lets a test fly with the base feed-forward off. Sets the
    // UAM_FF parameter (unknown bits dropped), so the two never disagree.
    void set_feedforward(int ff_bits);
    int feedforward() const { return ctrl_.ff; }
    // The controller configuration the parameters produced (gains, ff, allocation range).
    const ah_uam_ctrl_t &controller() const { return ctrl_; }
    const ah_est_params_t &estimator_params() const { return est_p_; }
    double land_speed() const { return land_speed_; }

    const AppCounters &counters() const { return cnt_; }
    const AppDiag &diag() const { return diag_; }
    const sensors::SensorHub &hub() const { return hub_; }
    const ah_est_t &estimator() const { return est_; }
    const dxl::Xh430Chain &chain() const { return chain_; }
    const esc::EscOutputs &esc() const { return esc_; }
    const mav::Node &node() const { return node_; }
    // The node for a host simulation that answers HIL frames through it (the SITL binary's
    // HIL_ACTUATOR_CONTROLS, on the node's own channels and link budgets).
    mav::Node &node_mut() { return node_; }
    const mission::Mission &mission() const { return mission_; }
    const cal::PowerOnGyroBias &power_on_gyro() const { return gyro_on_; }
    const ah_vehicle_t &vehicle() const { return vehicle_; }
    // MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN was accepted (disarmed) and its ACK handed to the
    // link: the caller resets the MCU once the ACK has left (Teensy main), or builds the
    // application again over the same storage (host library). Parameters persist.
    bool reboot_requested() const { return node_.outputs().reboot_requested; }
    bool setup_ok() const { return setup_ok_; }

    // The RS485 port of the XH430 chain and the ESC timer outlive the application.
    FlightApp(hal::Uart &dxl_uart, hal::Pwm &esc_pwm)
        : dxl_uart_(dxl_uart), chain_(dxl_uart), servo_bus_(dxl_uart, chain_), esc_(esc_pwm) {}
    // The Dynamixel bus beyond the cycle: boot probe / report, pass-through.
    const ServoBus &servo_bus() const { return servo_bus_; }

private:
    static constexpr uint32_t kBootReportDelayUs = 1000000;
    // ESC end-point calibration: the maximum pulse while the user connects the battery
    // and the ESCs beep (their "throttle range" procedure), then the minimum
    static constexpr uint32_t kEscCalHighUs = 10000000, kEscCalLowUs = 4000000;
    esc::CalPhase esc_cal_seen_ = esc::CalPhase::Idle;
    void report_boot();
    uint32_t boot_report_due_us_ = 0;
    bool boot_reported_ = true;
    uint8_t param_load_ = 0;
    bool watchdog_reset_ = false;
    comm::ByteLink *radio_link_ = nullptr, *companion_link_ = nullptr;
    hal::I2cBus *buses_[4] = {};  // the distinct sensor buses
    int n_buses_ = 0;
    void imu_task(uint32_t now_us);
    void imu_sample(const sensors::HubOutput &o, uint32_t now_us);
    void time_update();
    void aiding_task(uint32_t now_us);
    void control_task(uint32_t now_us);
    void write_outputs(const float u[esc::kNumMotors], const double amps[AH_NUM_JOINTS], uint32_t now_us);
    void dxl_task(uint32_t now_us);
    void mavlink_task(uint32_t now_us);
    void current_state(double xi[AH_NQ], double nu[AH_NV]) const;
    // pick-and-place (mission/): description + commands from the node, one step per control pass
    void mission_input(const double xi[AH_NQ], const double nu[AH_NV], uint32_t now_us, mission::Input &in);
    void mission_commands(uint32_t now_us);
    bool mission_step(const double xi[AH_NQ], const double nu[AH_NV], bool armed, uint32_t now_us);
    void report_mission(uint32_t now_us);   // AH_MISSION_STATUS through the node
    mission::Description seen_or_planned_pallet(const mav::SeenPallet &sp, uint32_t now_us);
    // flight_mission_sense.cpp: health, load and landing inputs, the seen pallet's re-plan
    mission::Health mission_health(const double xi[AH_NQ], const double nu[AH_NV]) const;
    void mission_sense(const double xi[AH_NQ], const double nu[AH_NV], mission::Input &in);
    void mission_observe(uint32_t now_us, const mission::Input &in);
    void count(int rc);
    // estimator side (flight_estimator_inputs.cpp): the camera frame at its exposure time, the
    // IMU change-over (bias and its covariance carried across), gyro-only propagation
    void camera_task(uint32_t now_us);
    void imu_changeover(uint8_t source);
    void estimator_reset();
    ah_est_hist_t hist_{};
    uint8_t imu_source_seen_ = 0;
    uint8_t imu_seen_ = 0;        // bits 1 LSM6DSOX, 2 MPU6050: healthy at least once since boot
    uint8_t imu_told_[2] = {0, 0};  // each IMU's state last told (0 ok, 1 lost, 2 stuck)
    void imu_states_report();
    double bias_of_[3][3] = {};       // gyro bias last estimated for each IMU source [rad/s]
    bool bias_known_[3] = {};
    uint32_t cam_told_us_ = 0;        // last "camera frames refused" STATUSTEXT
    bool cam_told_ = false;
    uint32_t cam_usable_us_ = 0;      // arrival of the last frame not refused for its timing
    bool cam_usable_ = false;
    // node parameters -> ctrl_.base / .arm / .ff / .alloc, est_p_, land_speed_
    void apply_params();
    // calibration side (flight_app_cal.cpp): ROT_* / SRV_* -> vehicle_ and controller,
    // CAL_* -> the sensor corrections, the power-on gyro bias, PREFLIGHT_CALIBRATION jobs
    void apply_vehicle_params();
    void apply_cal_params();
    void correct_imu(const double g_raw[3], const double a_raw[3], double g[3], double a[3]) const;
    void correct_mag(const double raw[3], double m[3]) const;
    void begin_calibration(uint32_t now_us);
    void calibration_imu(const double g_raw[3], const double a_raw[3], const double g[3], uint32_t now_us);
    void calibration_task(uint32_t now_us);
    void store_cal(int first_param, const double v[3]);
    // failsafe monitors, land detector, levelled descent, servo loss (flight_safety.cpp)
    void safety_inputs(uint32_t now_us, mav::VehicleInputs &in);  // before each node_.update
    // true: the descent flies, not the controller (throttles in u, the arm's hold currents in amps)
    bool safety_control(uint32_t now_us, float u[esc::kNumMotors], double amps[AH_NUM_JOINTS]);
    void descent_arm_hold(double amps[AH_NUM_JOINTS]);
    void safety_reset(uint32_t now_us);
    double no_source_touchdown_s() const;  // [s] descent start -> ground, no source left
    double no_source_profile(double &peak, double &brake_at, double &brake_s) const;
    safety::SensorMonitor monitor_;
    safety::LandDetector land_det_;
    safety::LevelDescent descent_;
    double hover_u_ = 0;          // [%] collective throttle low-passed while the controller flies
    double hover_rotor_[4] = {};  // [%] each rotor's throttle, low-passed likewise (the trim)
    double hover_held_[4] = {};   // their values when the descent began
    bool descent_on_ = false;
    double descent_h_ = 0;        // [m] height the descent began at (its no-source timeout)
    double descent_h0_ = 0;       // [m] ... unclamped (with the barometer: the height above ground)
    double baro_z0_ = 0;          // [m] the pressure altitude then
    bool have_baro0_ = false;
    bool arm_safe_done_ = false;
    uint64_t cam_seen_time_ = 0;  // camera pose timestamp last consumed by the land detector
    uint64_t descent_cam_time_ = 0;  // ... and by the levelled descent
    uint32_t cam_rx_us_ = 0;
    uint32_t baro_seen_t_ = 0;    // barometer sample time last consumed by the land detector
    uint32_t baro_rx_us_ = 0;     // ... and when it came
    double joint_hold_[2] = {};   // [rad] the arm's position when the levelled descent began
    ah_arm_state_t arm_hold_{};   // the arm loop holding it there
    uint32_t safety_us_ = 0;
    uint32_t dxl_cycles_seen_ = 0;

    AppConfig cfg_{};
    ah_vehicle_t vehicle_{};
    sensors::SensorHub hub_;
    ah_est_params_t est_p_{};
    ah_est_t est_{};
    ah_uam_ctrl_t ctrl_{};
    ah_uam_state_t ctrl_s_{};
    ah_uam_setpoint_t sp_{};
    hal::Uart &dxl_uart_;
    dxl::Xh430Chain chain_;
    ServoBus servo_bus_;
    esc::EscOutputs esc_;
    mav::Node node_;
    mav::VehicleInputs vin_{};

    StateSource source_ = StateSource::Estimator;
    double ext_xi_[AH_NQ] = {0, 0, 0, 1, 0, 0, 0, 0, 0};
    double ext_nu_[AH_NV] = {};
    double battery_v_ = 0.0;
    uint32_t sp_host_us_ = 0;       // arrival of the last host setpoint
    bool sp_host_seen_ = false;
    uint32_t node_sp_used_us_ = 0;  // arrival time of the node setpoint in use
    bool land_active_ = false;
    double land_v_ = 0.0;           // LAND's descent rate now, ramping up to land_speed_ [m/s]
    double land_still_s_ = 0.0;     // LAND: time near the arming height and still [s]
    bool land_idle_ = false;        // LAND touched down: rotors idle, controller reset
    static constexpr double kLandStillVz = 0.1;  // [m/s]
    static constexpr double kLandIdleS = 0.3;    // [s]
    static constexpr double kLandAccel = 0.5;  // [m/s^2]
    double land_speed_ = 0.3;       // LAND descent rate in force [m/s] (LAND_SPEED)
    uint32_t params_seen_ = 0;      // node parameter generation last applied
    double arm_z_ = 0.0;
    bool was_armed_ = false;

    uint32_t next_imu_us_ = 0, next_control_us_ = 0, next_mag_us_ = 0, next_baro_us_ = 0;
    uint32_t last_predict_us_ = 0;  // stamp of the newest sample in the estimate (camera ages)
    uint32_t last_imu_us_ = 0;      // stamp of the newest accepted IMU sample (its dt)
    uint32_t last_mag_t_ = 0, last_baro_t_ = 0;  // sample stamps already used
    double node_joint_seen_[2] = {};
    bool have_predict_ = false;
    uint32_t last_control_us_ = 0;
    bool have_control_ = false;
    uint32_t last_dxl_cycle_ = 0;
    mission::Mission mission_;
    mission::Description mission_desc_{};
    bool mission_loaded_ = false;
    mission::Phase mission_seen_ = mission::Phase::Idle;
    uint64_t mission_clock_us_ = 0;   // 64-bit mission time (micros() wraps after 71 min)
    uint32_t mission_last_us_ = 0;
    bool mission_clock_init_ = false;
    uint32_t mission_report_us_ = 0;  // last AH_MISSION_STATUS
    uint32_t seen_pallet_used_us_ = 0;  // the LANDING_TARGET last handed to the mission
    bool seen_pallet_said_ = false;
    AppCounters cnt_{};
    // test ratios of the last kRatioFrames camera frames (sustained-divergence check)
    static constexpr int kRatioFrames = 8;  // 8 flips in a row at 10 % each: 1e-8
    double cam_ratio_[kRatioFrames] = {};
    uint32_t cam_frames_seen_ = 0;
    AppDiag diag_{};
    bool setup_ok_ = false;
    cal::PowerOnGyroBias gyro_on_;
    cal::PreflightCal precal_;
    double cal_gyr_[3] = {}, cal_acc_[3] = {}, cal_mag_off_[3] = {};
    double cal_mag_S_[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    uint32_t cal_report_us_ = 0;
    bool gyro_moved_told_ = false;
    // MAV_CMD_DO_MOTOR_TEST (thrust stand): one ESC at a throttle until a deadline
    void motor_test_task(uint32_t now_us);
    uint8_t motor_test_ = 0;        // 1..4, 0: none
    float motor_test_u_ = 0.0f;
    uint32_t motor_test_end_us_ = 0;
};

}  // namespace ah::app
