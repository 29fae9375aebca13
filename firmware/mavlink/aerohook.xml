<?xml version="1.0"?>
<!-- aerohook MAVLink dialect: what common.xml lacks (arm joint state and targets,
     joint sensors for HIL, estimator health, link statistics). Message ids in the
     private range 42000-42099 and command ids 42100+ agreed for this project; C and
     Python code are generated from this file by mavgen at build time (make mavlink).
     Frames: joint angles follow the DH table of SPEC section 3 (joint 1 yaw, joint 2
     pitch, zero = arm hanging straight down). -->
<mavlink>
  <include>common.xml</include>
  <version>3</version>
  <dialect>0</dialect>
  <enums>
    <enum name="AH_MODE">
      <description>aerohook flight mode, sent as HEARTBEAT.custom_mode (with MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) and set by MAV_CMD_DO_SET_MODE param2.</description>
      <entry value="0" name="AH_MODE_MANUAL"><description>Attitude from the pilot / ground station, no position hold.</description></entry>
      <entry value="1" name="AH_MODE_HOLD"><description>Hold the current position (also the first GCS-loss failsafe stage).</description></entry>
      <entry value="2" name="AH_MODE_LAND"><description>Descend at the landing rate and disarm on touchdown.</description></entry>
      <entry value="3" name="AH_MODE_OFFBOARD"><description>Follow SET_POSITION_TARGET_LOCAL_NED setpoints.</description></entry>
    </enum>
    <enum name="AH_FAILSAFE" bitmask="true">
      <description>Active failsafe causes (AH_ESTIMATOR_HEALTH.failsafe and STATUSTEXT events).</description>
      <entry value="1" name="AH_FAILSAFE_GCS_HOLD"><description>GCS heartbeat lost for FS_GCS_HOLD_S: holding.</description></entry>
      <entry value="2" name="AH_FAILSAFE_GCS_LAND"><description>GCS heartbeat lost for FS_GCS_LAND_S: landing.</description></entry>
      <entry value="4" name="AH_FAILSAFE_BATTERY"><description>Battery below FS_BATT_LOW_V: landing.</description></entry>
      <entry value="8" name="AH_FAILSAFE_ESTIMATOR"><description>Estimator diverged: disarmed on the ground, landing in the air.</description></entry>
    </enum>
    <enum name="AH_ESTIMATOR_FLAGS" bitmask="true">
      <description>Estimator status bits.</description>
      <entry value="1" name="AH_EST_CONVERGED"><description>Covariances below the arming thresholds.</description></entry>
      <entry value="2" name="AH_EST_DIVERGED"><description>Innovation test ratio or covariance out of bounds.</description></entry>
      <entry value="4" name="AH_EST_CAMERA_FUSED"><description>A camera pose was fused within the last second.</description></entry>
    </enum>
    <enum name="MAV_CMD">
      <entry value="42100" name="MAV_CMD_AH_SET_JOINT_TARGET" hasLocation="false" isDestination="false">
        <description>Set the arm joint targets (SPEC DH joint angles).</description>
        <param index="1" label="Joint 1" units="rad">Joint 1 (yaw) target angle.</param>
        <param index="2" label="Joint 2" units="rad">Joint 2 (pitch) target angle.</param>
        <param index="3" label="Speed" units="rad/s" minValue="0">Maximum joint speed, 0 = servo default.</param>
        <param index="4">Empty</param>
        <param index="5">Empty</param>
        <param index="6">Empty</param>
        <param index="7">Empty</param>
      </entry>
    </enum>
  </enums>
  <messages>
    <message id="42000" name="AH_JOINT_STATE">
      <description>Arm joint state measured by the Dynamixel servos and the active targets.</description>
      <field type="uint64_t" name="time_usec" units="us">Timestamp (time since boot).</field>
      <field type="float[2]" name="position" units="rad">Joint angles (joint 1 yaw, joint 2 pitch).</field>
      <field type="float[2]" name="velocity" units="rad/s">Joint rates.</field>
      <field type="float[2]" name="effort" units="N.m">Joint torques from the servo current (eq 3.39).</field>
      <field type="float[2]" name="target" units="rad">Active joint target angles.</field>
      <field type="uint8_t" name="torque_enabled">Bit i set: servo i has torque enabled.</field>
      <field type="uint8_t" name="health">Bit i set: servo i answers and reports no hardware error.</field>
    </message>
    <message id="42001" name="AH_JOINT_TARGET">
      <description>Arm joint targets (streamed alternative to MAV_CMD_AH_SET_JOINT_TARGET).</description>
      <field type="uint8_t" name="target_system">System ID.</field>
      <field type="uint8_t" name="target_component">Component ID.</field>
      <field type="float[2]" name="position" units="rad">Joint target angles.</field>
      <field type="float[2]" name="velocity" units="rad/s">Feed-forward joint rates (NaN = none).</field>
    </message>
    <message id="42002" name="AH_HIL_JOINT_SENSOR">
      <description>Simulated joint sensors for HIL (sent with HIL_SENSOR, same time_usec).</description>
      <field type="uint64_t" name="time_usec" units="us">Simulation time, equal to the matching HIL_SENSOR.time_usec.</field>
      <field type="float[2]" name="position" units="rad">Joint angles as the encoders read them.</field>
      <field type="float[2]" name="velocity" units="rad/s">Joint rates.</field>
      <field type="float[2]" name="effort" units="N.m">Joint torques.</field>
    </message>
    <message id="42003" name="AH_ESTIMATOR_HEALTH">
      <description>State estimator health and active failsafes.</description>
      <field type="uint64_t" name="time_usec" units="us">Timestamp (time since boot).</field>
      <field type="float[3]" name="pos_std" units="m">Position standard deviations (ENU).</field>
      <field type="float[3]" name="att_std" units="rad">Attitude error standard deviations (FLU).</field>
      <field type="float" name="innovation_ratio">Largest innovation test ratio of the last updates (1 = gate).</field>
      <field type="uint16_t" name="flags" enum="AH_ESTIMATOR_FLAGS" display="bitmask">Estimator status bits.</field>
      <field type="uint8_t" name="failsafe" enum="AH_FAILSAFE" display="bitmask">Active failsafes.</field>
    </message>
    <message id="42004" name="AH_LINK_STATS">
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
  </messages>
</mavlink>
