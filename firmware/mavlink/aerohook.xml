<?xml version="1.0"?>
<!-- aerohook MAVLink dialect: what common.xml lacks (arm joint state and targets,
     joint sensors for HIL, estimator health, link statistics). Message ids 44800-44899
     and command ids 44900-44999: blocks no dialect shipped with pymavlink uses (the
     ICAROUS dialect, included by ardupilotmega.xml, holds 42000-42001); C and
     Python code are generated from this file by mavgen at build time (make mavlink).
     Frames: joint angles follow the DH table of docs/conventions.md (joint 1 yaw, joint 2
     pitch, zero = arm hanging straight down). -->
<mavlink>
  <include>development.xml</include>
  <version>3</version>
  <dialect>0</dialect>
  <enums>
    <enum name="AH_MODE">
      <description>aerohook flight mode, sent as HEARTBEAT.custom_mode (with MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) and set by MAV_CMD_DO_SET_MODE param2 or SET_MODE. The numbers are those of the ArduCopter modes of the same meaning, which pymavlink and MAVProxy assume for a generic multicopter; the standard modes service (AVAILABLE_MODES) names them for any ground station.</description>
      <entry value="0" name="AH_MODE_MANUAL"><description>Attitude from the pilot / ground station, no position hold (ArduCopter STABILIZE).</description></entry>
      <entry value="3" name="AH_MODE_MISSION"><description>Fly the uploaded mission (ArduCopter AUTO, MAV_STANDARD_MODE_MISSION).</description></entry>
      <entry value="4" name="AH_MODE_OFFBOARD"><description>Follow SET_POSITION_TARGET_LOCAL_NED setpoints, NAV_TAKEOFF and DO_REPOSITION targets (ArduCopter GUIDED).</description></entry>
      <entry value="5" name="AH_MODE_HOLD"><description>Hold the current position, also the first GCS-loss failsafe stage (ArduCopter LOITER, MAV_STANDARD_MODE_POSITION_HOLD).</description></entry>
      <entry value="6" name="AH_MODE_RTL"><description>Climb to RTL_ALT if lower, fly above home, then LAND (MAV_STANDARD_MODE_SAFE_RECOVERY).</description></entry>
      <entry value="9" name="AH_MODE_LAND"><description>Descend at the landing rate and disarm on touchdown (MAV_STANDARD_MODE_LAND).</description></entry>
    </enum>
    <enum name="AH_FAILSAFE" bitmask="true">
      <description>Active failsafe causes (AH_ESTIMATOR_HEALTH.failsafe and STATUSTEXT events).</description>
      <entry value="1" name="AH_FAILSAFE_GCS_HOLD"><description>GCS heartbeat lost for FS_GCS_HOLD_S: holding.</description></entry>
      <entry value="2" name="AH_FAILSAFE_GCS_LAND"><description>GCS heartbeat lost for FS_GCS_LAND_S: landing.</description></entry>
      <entry value="4" name="AH_FAILSAFE_BATTERY"><description>Battery below FS_BATT_LOW_V: landing.</description></entry>
      <entry value="8" name="AH_FAILSAFE_ESTIMATOR"><description>Estimator diverged (or its innovation ratio over FS_EST_RATIO): disarmed on the ground, levelled open-loop descent in the air.</description></entry>
      <entry value="16" name="AH_FAILSAFE_IMU_LOST"><description>No IMU delivers samples (FS_IMU_TIMEOUT): levelled open-loop descent.</description></entry>
      <entry value="32" name="AH_FAILSAFE_SENSOR_STUCK"><description>IMU samples identical for FS_STUCK_S: levelled open-loop descent.</description></entry>
      <entry value="64" name="AH_FAILSAFE_ATTITUDE"><description>Body rate over FS_RATE_MAX or tilt over TILT_MAX + 30 deg: levelled open-loop descent.</description></entry>
      <entry value="128" name="AH_FAILSAFE_CAMERA"><description>Camera poses stopped: HOLD after FS_CAM_HOLD_S, LAND after FS_CAM_LAND_S (SYS_STATUS errors_count1 only).</description></entry>
      <entry value="256" name="AH_FAILSAFE_SERVO"><description>Servos silent for FS_SERVO_S: arm to its safe pose, mission aborted (SYS_STATUS errors_count1 only).</description></entry>
      <entry value="512" name="AH_FAILSAFE_GEOFENCE"><description>Outside GF_MAX_DIST / GF_MAX_ALT: HOLD, then LAND (SYS_STATUS errors_count1 only).</description></entry>
    </enum>
    <enum name="AH_FAILSAFE_ACTION">
      <description>What the failsafe machine commands (diagnostics; the HEARTBEAT shows it as custom mode and MAV_STATE_CRITICAL / EMERGENCY).</description>
      <entry value="0" name="AH_FS_ACTION_NONE"><description>Nothing.</description></entry>
      <entry value="1" name="AH_FS_ACTION_HOLD"><description>Hold position.</description></entry>
      <entry value="2" name="AH_FS_ACTION_LAND"><description>Land on the estimator.</description></entry>
      <entry value="3" name="AH_FS_ACTION_DISARM"><description>Disarm (on the ground).</description></entry>
      <entry value="4" name="AH_FS_ACTION_LEVEL_DESCENT"><description>Level on the best remaining attitude source and descend at a fixed throttle ramp; disarm on the impact / stillness detector.</description></entry>
      <entry value="5" name="AH_FS_ACTION_ARM_SAFE"><description>Arm to its safe pose (no flight action).</description></entry>
    </enum>
    <enum name="AH_ESTIMATOR_FLAGS" bitmask="true">
      <description>Estimator status bits.</description>
      <entry value="1" name="AH_EST_CONVERGED"><description>Covariances below the arming thresholds.</description></entry>
      <entry value="2" name="AH_EST_DIVERGED"><description>Innovation test ratio or covariance out of bounds.</description></entry>
      <entry value="4" name="AH_EST_CAMERA_FUSED"><description>A camera pose was fused within the last second.</description></entry>
    </enum>
    <enum name="AH_SERVO_BUS_STATUS">
      <description>What the firmware knows about its Dynamixel bus (AH_JOINT_STATE.bus_status).</description>
      <entry value="0" name="AH_SERVO_BUS_RUNNING"><description>Set up, cycling (or not yet probed).</description></entry>
      <entry value="1" name="AH_SERVO_BUS_PROBING"><description>No set-up at the bus rate: looking for servos at the other standard rates.</description></entry>
      <entry value="2" name="AH_SERVO_BUS_NOT_FOUND"><description>No servo answers at any standard rate (power, wiring).</description></entry>
      <entry value="3" name="AH_SERVO_BUS_WRONG_SETTINGS"><description>A servo answers at another rate or ID (found_baud, found_id): run aerohook servo setup.</description></entry>
      <entry value="4" name="AH_SERVO_BUS_SETUP_FAILED"><description>The servos answer at the bus rate but the set-up fails (model, hardware error, a missing ID).</description></entry>
      <entry value="5" name="AH_SERVO_BUS_PASSTHROUGH"><description>The bus is bridged to a ground tool (SERIAL_CONTROL); the chain is stopped.</description></entry>
    </enum>
    <enum name="MAV_CMD">
      <entry value="44900" name="MAV_CMD_AH_SET_JOINT_TARGET" hasLocation="false" isDestination="false">
        <description>Set the arm joint targets (DH joint angles, docs/conventions.md).</description>
        <param index="1" label="Joint 1" units="rad">Joint 1 (yaw) target angle.</param>
        <param index="2" label="Joint 2" units="rad">Joint 2 (pitch) target angle.</param>
        <param index="3" label="Speed" units="rad/s" minValue="0">Maximum joint speed, 0 = servo default.</param>
        <param index="4">Empty</param>
        <param index="5">Empty</param>
        <param index="6">Empty</param>
        <param index="7">Empty</param>
      </entry>
      <entry value="44901" name="MAV_CMD_AH_MISSION_START" hasLocation="false" isDestination="false">
        <description>Start the uploaded pick-and-place mission (AH_PICK_PLACE_MISSION, or the standard mission as converted) from the ground; MAV_CMD_MISSION_START does the same. Refused (DENIED) when disarmed, without a valid mission or while one runs; TEMPORARILY_REJECTED while the estimator has not converged. Phase changes are reported as STATUSTEXT "Mission: PHASE".</description>
        <param index="1">Empty</param>
        <param index="2">Empty</param>
        <param index="3">Empty</param>
        <param index="4">Empty</param>
        <param index="5">Empty</param>
        <param index="6">Empty</param>
        <param index="7">Empty</param>
      </entry>
      <entry value="44902" name="MAV_CMD_AH_MISSION_ABORT" hasLocation="false" isDestination="false">
        <description>Abort the running pick-and-place mission: hold, then descend where the vehicle is (a carried pallet is set down under it, never dropped) and land. DENIED when no mission runs.</description>
        <param index="1">Empty</param>
        <param index="2">Empty</param>
        <param index="3">Empty</param>
        <param index="4">Empty</param>
        <param index="5">Empty</param>
        <param index="6">Empty</param>
        <param index="7">Empty</param>
      </entry>
    </enum>
    <enum name="AH_MISSION_PHASE">
      <description>Pick-and-place mission phase (firmware/src/mission/mission.h), in STATUSTEXT "Mission: NAME" on every change.</description>
      <entry value="0" name="AH_MISSION_PHASE_IDLE"><description>No mission has run.</description></entry>
      <entry value="1" name="AH_MISSION_PHASE_TAKEOFF"><description>Vertical climb to cruise_alt.</description></entry>
      <entry value="2" name="AH_MISSION_PHASE_FLY_TO_PALLET"><description>Level transit to above the pallet.</description></entry>
      <entry value="3" name="AH_MISSION_PHASE_DESCEND"><description>Descent until the hanging hook sits in the loop's opening.</description></entry>
      <entry value="4" name="AH_MISSION_PHASE_LOWER_HOOK"><description>Joint 2 swings the hook through the loop.</description></entry>
      <entry value="5" name="AH_MISSION_PHASE_LIFT"><description>Climb with the pallet.</description></entry>
      <entry value="6" name="AH_MISSION_PHASE_CARRY"><description>Transit to above the place point.</description></entry>
      <entry value="7" name="AH_MISSION_PHASE_PLACE"><description>Descent until the pallet rests.</description></entry>
      <entry value="8" name="AH_MISSION_PHASE_RELEASE"><description>Joint 2 swings the hook out of the loop.</description></entry>
      <entry value="9" name="AH_MISSION_PHASE_RETURN"><description>Climb and fly home.</description></entry>
      <entry value="10" name="AH_MISSION_PHASE_LAND"><description>Landing at home.</description></entry>
      <entry value="11" name="AH_MISSION_PHASE_DONE"><description>Mission over (motors disarmed).</description></entry>
      <entry value="12" name="AH_MISSION_PHASE_ABORT_HOLD"><description>Aborted: holding.</description></entry>
      <entry value="13" name="AH_MISSION_PHASE_ABORT_LAND"><description>Aborted: descending where it is.</description></entry>
    </enum>
    <enum name="AH_MISSION_ABORT">
      <description>Why the pick-and-place mission aborted (AH_MISSION_STATUS.abort_cause, STATUSTEXT "Mission abort: NAME").</description>
      <entry value="0" name="AH_MISSION_ABORT_NONE"><description>Not aborted.</description></entry>
      <entry value="1" name="AH_MISSION_ABORT_COMMAND"><description>MAV_CMD_AH_MISSION_ABORT, a LAND mode or a disarm.</description></entry>
      <entry value="2" name="AH_MISSION_ABORT_ESTIMATOR_FAULT"><description>Estimate invalid, too uncertain or the estimator failsafe.</description></entry>
      <entry value="3" name="AH_MISSION_ABORT_LINK_LOSS"><description>Ground station lost (GCS failsafe) longer than the mission's link timeout.</description></entry>
      <entry value="4" name="AH_MISSION_ABORT_TIMEOUT"><description>A phase took longer than its leg time plus margin.</description></entry>
      <entry value="5" name="AH_MISSION_ABORT_NOT_CAUGHT"><description>No load on the hook after the lift.</description></entry>
      <entry value="6" name="AH_MISSION_ABORT_NOT_PLACED"><description>The load did not come off the hook during the set-down.</description></entry>
    </enum>
    <enum name="AH_MISSION_FLAGS" bitmask="true">
      <description>AH_MISSION_STATUS.flags.</description>
      <entry value="1" name="AH_MISSION_LOADED"><description>A valid mission description is stored.</description></entry>
      <entry value="2" name="AH_MISSION_CARRYING"><description>The hook carries the pallet (sensed or inferred from the thrust).</description></entry>
      <entry value="4" name="AH_MISSION_SUCCESS"><description>The last mission ended in DONE without an abort.</description></entry>
    </enum>
  </enums>
  <messages>
    <message id="300" name="PROTOCOL_VERSION">
      <description>The MAVLink version service's PROTOCOL_VERSION (mavlink.io services/version.md, CRC_EXTRA 217), absent from the XML shipped in the pymavlink wheel; defined here with the standard's fields so the CRC matches what every ground station expects.</description>
      <field type="uint16_t" name="version">Currently active MAVLink version number * 100: v1.0 is 100, v2.0 is 200, etc.</field>
      <field type="uint16_t" name="min_version">Minimum MAVLink version supported</field>
      <field type="uint16_t" name="max_version">Maximum MAVLink version supported (set to the same value as version by default)</field>
      <field type="uint8_t[8]" name="spec_version_hash">The first 8 bytes (not characters printed in hex!) of the git hash.</field>
      <field type="uint8_t[8]" name="library_version_hash">The first 8 bytes (not characters printed in hex!) of the git hash.</field>
    </message>
    <message id="44800" name="AH_JOINT_STATE">
      <description>Arm joint state measured by the Dynamixel servos and the active targets.</description>
      <field type="uint64_t" name="time_usec" units="us">Timestamp (time since boot).</field>
      <field type="float[2]" name="position" units="rad">Joint angles (joint 1 yaw, joint 2 pitch).</field>
      <field type="float[2]" name="velocity" units="rad/s">Joint rates.</field>
      <field type="float[2]" name="effort" units="N.m">Joint torques from the servo current (eq 3.39).</field>
      <field type="float[2]" name="target" units="rad">Active joint target angles.</field>
      <field type="uint8_t" name="torque_enabled">Bit i set: servo i has torque enabled.</field>
      <field type="uint8_t" name="health">Bit i set: servo i answers and reports no hardware error.</field>
      <extensions/>
      <field type="uint8_t" name="bus_status" enum="AH_SERVO_BUS_STATUS">Servo bus state (0 while the chain runs, so the normal frame is unchanged on the wire).</field>
      <field type="uint32_t" name="found_baud" units="bit/s">Rate a misconfigured servo answered at (boot probe), 0 = none.</field>
      <field type="uint8_t" name="found_id">ID that answered at found_baud.</field>
    </message>
    <message id="44801" name="AH_JOINT_TARGET">
      <description>Arm joint targets (streamed alternative to MAV_CMD_AH_SET_JOINT_TARGET).</description>
      <field type="uint8_t" name="target_system">System ID.</field>
      <field type="uint8_t" name="target_component">Component ID.</field>
      <field type="float[2]" name="position" units="rad">Joint target angles.</field>
      <field type="float[2]" name="velocity" units="rad/s">Feed-forward joint rates (NaN = none).</field>
    </message>
    <message id="44802" name="AH_HIL_JOINT_SENSOR">
      <description>Simulated joint sensors for HIL (sent with HIL_SENSOR, same time_usec).</description>
      <field type="uint64_t" name="time_usec" units="us">Simulation time, equal to the matching HIL_SENSOR.time_usec.</field>
      <field type="float[2]" name="position" units="rad">Joint angles as the encoders read them.</field>
      <field type="float[2]" name="velocity" units="rad/s">Joint rates.</field>
      <field type="float[2]" name="effort" units="N.m">Joint torques.</field>
    </message>
    <message id="44803" name="AH_ESTIMATOR_HEALTH">
      <description>State estimator health and active failsafes.</description>
      <field type="uint64_t" name="time_usec" units="us">Timestamp (time since boot).</field>
      <field type="float[3]" name="pos_std" units="m">Position standard deviations (ENU).</field>
      <field type="float[3]" name="att_std" units="rad">Attitude error standard deviations (FLU).</field>
      <field type="float" name="innovation_ratio">Largest innovation test ratio of the last updates (1 = gate).</field>
      <field type="uint16_t" name="flags" enum="AH_ESTIMATOR_FLAGS" display="bitmask">Estimator status bits.</field>
      <field type="uint8_t" name="failsafe" enum="AH_FAILSAFE" display="bitmask">Active failsafes.</field>
    </message>
    <message id="44804" name="AH_LINK_STATS">
      <description>Per-link counters of the firmware's MAVLink layer (sent on MAV_CMD_REQUEST_MESSAGE).</description>
      <field type="uint32_t" name="tx_bytes" units="bytes">Bytes queued for transmission.</field>
      <field type="uint32_t" name="tx_overflows">Frames that did not fit the transmit buffer (must stay 0).</field>
      <field type="uint32_t" name="tx_deferred">Telemetry frames postponed because the byte budget was short.</field>
      <field type="uint32_t" name="rx_frames">Frames received with a good CRC.</field>
      <field type="uint32_t" name="rx_bad_crc">Frames dropped for a bad CRC.</field>
      <field type="uint32_t" name="rx_bad_signature">Frames dropped for a missing, wrong or replayed signature.</field>
      <field type="uint16_t" name="budget_bytes_per_s" units="bytes/s">Transmit byte budget of the link (0 = unlimited).</field>
      <field type="uint8_t" name="link">Link index (0 radio, 1 USB, 2 companion).</field>
      <field type="uint8_t" name="signing">1 if signing is enforced on this link.</field>
    </message>
    <message id="44805" name="AH_PICK_PLACE_MISSION">
      <description>Upload the pick-and-place mission (started by MAV_CMD_AH_MISSION_START). Positions in the vehicle's local world frame as ENU (x east, y north, z up; NOT the NED of LOCAL_POSITION_NED), bottom centres of the pallet and of its destination. The firmware answers STATUSTEXT "Mission accepted" or "Mission refused: ...".</description>
      <field type="uint8_t" name="target_system">System ID.</field>
      <field type="uint8_t" name="target_component">Component ID.</field>
      <field type="float[3]" name="pallet" units="m">Pallet bottom centre, ENU.</field>
      <field type="float" name="pallet_yaw" units="rad">Pallet heading (its loop spans x_P), ENU yaw from x_E towards y_E.</field>
      <field type="float[3]" name="place" units="m">Where the pallet is to be set down (bottom centre), ENU.</field>
      <field type="float" name="cruise_alt" units="m">Base height for empty transits (ENU z).</field>
      <field type="float" name="carry_alt" units="m">Base height while carrying (ENU z).</field>
      <field type="float" name="pallet_mass" units="kg">Pallet mass for the load detection, 0 = firmware default.</field>
      <field type="float" name="speed_xy" units="m/s">Horizontal transit speed, 0 = firmware default.</field>
    </message>
    <message id="44806" name="AH_MISSION_STATUS">
      <description>Pick-and-place mission state: sent on every phase change, at 1 Hz while a mission runs and on MAV_CMD_REQUEST_MESSAGE.</description>
      <field type="uint64_t" name="time_usec" units="us">Timestamp (time since boot).</field>
      <field type="float" name="load_mass" units="kg">Supported mass above the empty-hook baseline (0 outside lift..return).</field>
      <field type="uint8_t" name="phase" enum="AH_MISSION_PHASE">Current phase.</field>
      <field type="uint8_t" name="abort_cause" enum="AH_MISSION_ABORT">Why the current / last mission aborted.</field>
      <field type="uint8_t" name="flags" enum="AH_MISSION_FLAGS" display="bitmask">Mission flags.</field>
    </message>
  </messages>
</mavlink>
