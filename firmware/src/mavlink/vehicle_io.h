// vehicle_io.h — what the MAVLink layer reads from the rest of the firmware and what
// it hands back, as plain structs. The lead's main loop fills VehicleInputs from the
// drivers, the estimator and the ESC/servo modules; the MAVLink layer never calls
// them. Frames: ENU world, FLU body, quaternions [w, x, y, z] body -> world (docs/conventions.md);
// conversion to MAVLink's NED/FRD happens at the message boundary only.
#pragma once

#include <cstdint>

#include "mission/mission_description.h"

namespace ah::mav {

// MAV_SYS_STATUS_SENSOR bit masks (common.xml) for SYS_STATUS; filled by the drivers.
struct SensorHealth {
    uint32_t present = 0;
    uint32_t enabled = 0;
    uint32_t healthy = 0;
    uint32_t i2c_errors = 0;     // failed transfers on the sensor buses since start-up
    uint32_t i2c_bus_stuck = 0;  // of which with SDA held low
};

struct EstimatorStatus {
    uint64_t time_us = 0;
    bool converged = false;       // covariances below the arming thresholds
    bool diverged = false;        // the estimator's own divergence verdict
    bool camera_fused = false;
    double q[4] = {1, 0, 0, 0};   // attitude, body FLU -> world ENU
    double omega[3] = {0, 0, 0};  // body rates FLU [rad/s]
    double pos[3] = {0, 0, 0};    // ENU [m]
    double vel[3] = {0, 0, 0};    // ENU [m/s]
    double pos_std[3] = {0, 0, 0};
    double att_std[3] = {0, 0, 0};
    double innovation_ratio = 0;  // largest test ratio of the latest updates
    // what the divergence failsafe reads: the SMALLEST test ratio of the last 8
    // camera frames. One outlier (a flipped marker) is the gate's business and must
    // not land the vehicle; a diverged filter fails every frame.
    double sustained_ratio = 0;
};

struct Battery {
    bool valid = false;
    float voltage_v = 0;
    float current_a = -1;         // < 0: not measured
    int8_t remaining_pct = -1;    // -1: unknown
};

struct ImuSample {
    uint64_t time_us = 0;
    double accel[3] = {0, 0, 0};  // specific force, FLU [m/s^2]
    double gyro[3] = {0, 0, 0};   // FLU [rad/s]
    double mag[3] = {0, 0, 0};    // FLU [gauss]
    double temperature_c = 0;
};

struct BaroSample {
    double pressure_hpa = 0;
    double temperature_c = 0;
};

struct JointState {
    double position[2] = {0, 0};  // DH joint angles [rad]
    double velocity[2] = {0, 0};  // [rad/s]
    double effort[2] = {0, 0};    // [N m]
    uint8_t torque_enabled = 0;   // bit i: servo i
    uint8_t health = 0;           // bit i: servo i answers without hardware error
    uint8_t bus_status = 0;       // AH_SERVO_BUS_STATUS (0 = running)
    uint32_t found_baud = 0;      // a misconfigured servo answered at this rate (boot probe)
    uint8_t found_id = 0;
};

// What the application's monitors (firmware/src/safety) found, for the failsafe machine.
struct SafetyInputs {
    bool landed = true;           // the estimator-independent land detector
    bool imu_lost = false;        // no IMU delivers samples
    bool imu_stuck = false;       // identical IMU samples over the window
    bool attitude_limit = false;  // body rate or tilt beyond the limits
    bool servo_lost = false;      // the servos stopped answering
    // the last camera frame the estimator could use (not refused for its age or a missing
    // stamp): the camera-loss failsafe counts from it once one came (frames that arrive
    // but are all too late are a lost camera, not a live one)
    bool cam_usable_valid = false;
    uint32_t cam_usable_us = 0;
};

struct VehicleInputs {
    SensorHealth sensors;
    EstimatorStatus estimator;
    Battery battery;
    ImuSample imu;
    BaroSample baro;
    JointState joints;
    uint16_t esc_pulse_us[4] = {0, 0, 0, 0};  // as sent to the ESCs
    double throttle_pct = 0;      // pilot / collective throttle input (pre-arm check)
    bool airborne = false;        // from the land detector
    uint16_t cpu_load_permille = 0;
    bool mission_loaded = false;  // a valid AH_PICK_PLACE_MISSION is stored (start can work)
    bool mission_active = false;  // a mission is flying (not idle / done)
    // the ESCs are locked at minimum after a watchdog reset (esc_output.h): arming needs
    // the MAVLink "force" (param2 = 21196), which clears the lockout
    bool esc_reset_lockout = false;
    // on-board calibration (calibration/calibration.h): the power-on gyro bias is not
    // estimated yet (the vehicle moved), or a MAV_CMD_PREFLIGHT_CALIBRATION job runs
    bool gyro_bias_pending = false;
    bool calibrating = false;
    bool motor_test_active = false;  // MAV_CMD_DO_MOTOR_TEST spins one ESC (disarmed, on a stand)
    // the servo bus is bridged to a ground tool (SERIAL_CONTROL): arming is refused
    bool servo_passthrough = false;
    SafetyInputs safety;
};

// Camera pose from VISION_POSITION_ESTIMATE (Raspberry Pi), already in ENU / FLU.
struct CameraPose {
    bool fresh = false;           // set on arrival; the consumer clears it
    uint64_t time_us = 0;         // sender's timestamp [us]
    bool stamps_promised = false; // it came on a link that synchronised its clock (TIMESYNC): 0 = unstamped
    double pos[3] = {0, 0, 0};    // ENU [m]
    double q[4] = {1, 0, 0, 0};   // body FLU -> world ENU
    double pos_var[3] = {-1, -1, -1};  // ENU variances [m^2], < 0: not given
    uint8_t reset_counter = 0;
};

// The pallet the companion's camera sees (LANDING_TARGET, MAV_FRAME_LOCAL_NED), in ENU.
struct SeenPallet {
    bool valid = false;
    uint32_t time_us = 0;         // local arrival time
    double pos[3] = {0, 0, 0};    // pallet frame origin, ENU [m]
    double yaw = 0;               // ENU heading of the pallet's x axis [rad]
};

struct PositionSetpoint {
    bool valid = false;
    uint32_t time_us = 0;         // local arrival time
    uint16_t type_mask = 0;       // POSITION_TARGET_TYPEMASK as received
    double pos[3] = {0, 0, 0};    // ENU [m]
    double vel[3] = {0, 0, 0};    // ENU [m/s]
    double yaw = 0;               // ENU yaw (from x_E towards y_E) [rad]
};

// HIL input (PX4 HIL_SENSOR + AH_HIL_JOINT_SENSOR), converted to FLU.
struct HilInput {
    bool fresh = false;           // a HIL_SENSOR arrived; the consumer clears it
    bool joints_fresh = false;
    uint64_t time_us = 0;         // simulator clock: the firmware's time in lockstep
    uint32_t fields_updated = 0;
    ImuSample imu;
    BaroSample baro;
    double joint_pos[2] = {0, 0};
    double joint_vel[2] = {0, 0};
    double joint_effort[2] = {0, 0};
};

// The fields of the mission description (mission/mission_description.h) an upload
// sets: AH_PICK_PLACE_MISSION carries them under the same names, as does the standard
// mission once converted (mission_convert.cpp); V3 names a 3-vector, S a scalar.
#define AH_MISSION_UPLOAD_FIELDS(V3, S) \
    V3(pallet) S(pallet_yaw) V3(place) S(cruise_alt) S(carry_alt) S(pallet_mass) S(speed_xy)

// An uploaded mission (ENU): the AH_MISSION_UPLOAD_FIELDS of desc are set, the others
// stay zero; zeros in the optional pallet_mass / speed_xy = defaults.
struct MissionUpload {
    bool fresh = false;           // set on arrival; the consumer clears it
    ah_mission_description_t desc{};
};

enum class MissionCommand : uint8_t { None, Start, Abort };

// What AH_MISSION_STATUS reports (values of AH_MISSION_PHASE / AH_MISSION_ABORT / AH_MISSION_FLAGS).
struct MissionStatus {
    uint8_t phase = 0;
    uint8_t abort_cause = 0;
    uint8_t flags = 0;
    float load_mass = 0;
};

// What the MAVLink layer decided, for the rest of the firmware to act on.
// SERIAL_CONTROL for the servo bus (the ground tool's pass-through, MAVLink common):
// the bytes to send on the Dynamixel UART and how to answer.
struct SerialControlRequest {
    bool fresh = false;           // set on arrival; the consumer clears it
    int8_t link = -1;             // where it came from (the reply goes back there)
    uint8_t flags = 0;            // SERIAL_CONTROL_FLAG
    uint16_t timeout_ms = 0;      // collect the reply this long
    uint32_t baudrate = 0;        // 0 = keep
    uint8_t count = 0;
    uint8_t data[70] = {};
};

struct CommandOutputs {
    bool armed = false;
    uint8_t mode = 0;             // AH_MODE (failsafe modes override the pilot's choice)
    uint8_t pilot_mode = 0;       // mode last set by the ground station
    double joint_target[2] = {0, 0};
    double joint_speed = 0;       // rad/s, 0 = servo default
    PositionSetpoint setpoint;
    CameraPose camera;
    SeenPallet seen_pallet;
    HilInput hil;
    bool reboot_requested = false;
    bool clear_esc_reset_lockout = false;  // a force-arm accepted the lockout away; the consumer clears it
    MissionUpload mission;
    MissionCommand mission_cmd = MissionCommand::None;  // accepted (ACKed) command; the consumer clears it
    float mission_speed_xy = 0;  // DO_CHANGE_SPEED while a mission flies [m/s]; 0 = none; the consumer clears it
    // MAV_CMD_PREFLIGHT_CALIBRATION accepted: 1 gyro, 2 magnetometer, 3 level accelerometer,
    // 255 cancel (all parameters 0); the consumer clears it
    uint8_t calibration_request = 0;
    // MAV_CMD_DO_MOTOR_TEST accepted: motor 1..4 at throttle [%] for timeout [s] (0 s: stop);
    // fresh until the consumer takes it
    struct MotorTest {
        bool fresh = false;
        uint8_t motor = 0;
        float throttle_pct = 0;
        float timeout_s = 0;
    } motor_test;
    SerialControlRequest serial;
    // failsafe: the levelled open-loop descent replaces the controller (mode is LAND);
    // arm_safe parks the arm; fs_action is the machine's FailsafeAction (diagnostics)
    bool level_descent = false;
    bool arm_safe = false;
    uint8_t fs_action = 0;
};

}  // namespace ah::mav
