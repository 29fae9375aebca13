"""The firmware's MAVLink layer at the message level (firmware host library), with
pymavlink and the aerohook dialect as the independent other end: telemetry decoding
and frame conventions, the parameter protocol and its store, commands, setpoints,
camera poses, HIL and the failsafe state machine."""
from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook.gcs.modes import ah_mode
from helpers.mav_helpers import bytewise_int, D, fw, Gcs, int_from_bytewise, tunables  # noqa: F401 (fw: the fixture)

RADIO, USB = 0, 1


class Bench:
    """Firmware node + a GCS on each link; time in microseconds."""

    def __init__(self, fw, kinds=(RADIO, USB), tx_space=None):
        self.node = fw.FwMavlink(kinds, tx_space)
        self.gcs = Gcs()
        self.t = 0

    def run(self, seconds: float, step_us: int = 2000, feed: dict[int, bytes] | None = None) -> dict[int, list]:
        out: dict[int, list] = {k: [] for k in range(self.node.n_links)}
        for link, data in (feed or {}).items():
            self.node.feed(link, data)
        for _ in range(max(1, int(seconds * 1e6 / step_us))):
            self.t += step_us
            self.node.update(self.t)
            for k in out:
                data = self.node.take_tx(k)
                if data:
                    out[k] += self.gcs.parse(data)
        return out

    def send(self, link: int, data: bytes, seconds: float = 0.4) -> list:
        return self.run(seconds, feed={link: data})[link]


def of(msgs, name):
    return [m for m in msgs if m.get_type() == name]


# ------------------------------------------------------------------ telemetry
def test_every_emitted_message_decodes_and_follows_the_frames(fw):
    b = Bench(fw, kinds=(USB,))
    i = b.node.inputs
    q_enu = Rotation.from_euler("ZYX", [0.7, -0.2, 0.3])          # yaw, pitch, roll of FLU in ENU
    x, y, z, w = q_enu.as_quat()
    i.q = [w, x, y, z]
    i.omega = [0.1, -0.2, 0.3]
    i.pos, i.vel = [1.0, 2.0, 3.0], [0.4, -0.5, 0.6]
    i.accel, i.gyro, i.mag = [0.1, 0.2, 9.7], [0.01, 0.02, 0.03], [0.2, -0.1, -0.4]
    i.joint_pos, i.joint_vel, i.joint_effort = [0.3, -0.4], [0.1, 0.2], [0.05, -0.06]
    i.esc_us = [1100, 1200, 1300, 1400]
    b.node.push_inputs()
    msgs = b.run(1.0)[0]
    n_att_first_second = len(of(msgs, "ATTITUDE_QUATERNION"))
    msgs += b.send(0, b.gcs.frame("param_request_list", 1, 1), 0.1)
    msgs += b.send(0, b.gcs.command(D.MAV_CMD_REQUEST_MESSAGE, D.MAVLINK_MSG_ID_AH_LINK_STATS), 0.1)
    msgs += b.send(0, b.gcs.command(400, 1.0), 0.1)  # arm -> COMMAND_ACK + STATUSTEXT
    assert not of(msgs, "BAD_DATA")
    types = {m.get_type() for m in msgs}
    assert {"HEARTBEAT", "SYS_STATUS", "ATTITUDE_QUATERNION", "LOCAL_POSITION_NED", "HIGHRES_IMU", "SCALED_PRESSURE",
            "SERVO_OUTPUT_RAW", "AH_JOINT_STATE", "AH_ESTIMATOR_HEALTH", "PARAM_VALUE", "COMMAND_ACK", "STATUSTEXT",
            "AH_LINK_STATS"} <= types
    hb = of(msgs, "HEARTBEAT")[0]
    assert (hb.type, hb.autopilot) == (D.MAV_TYPE_QUADROTOR, D.MAV_AUTOPILOT_GENERIC)
    # ATTITUDE_QUATERNION is q_NED_FRD: rotate with scipy's own frame change
    ned_from_enu = Rotation.from_matrix([[0, 1, 0], [1, 0, 0], [0, 0, -1]])
    flu_from_frd = Rotation.from_matrix(np.diag([1.0, -1.0, -1.0]))
    ref = ned_from_enu * q_enu * flu_from_frd
    att = of(msgs, "ATTITUDE_QUATERNION")[-1]
    got = Rotation.from_quat([att.q2, att.q3, att.q4, att.q1])
    assert (got.inv() * ref).magnitude() < 1e-6
    assert (att.rollspeed, att.pitchspeed, att.yawspeed) == pytest.approx((0.1, 0.2, -0.3), abs=1e-6)
    # the roll/pitch/yaw a GCS shows equal the NED Euler angles of the same attitude
    yaw, pitch, roll = ref.as_euler("ZYX")
    assert (yaw, pitch, roll) == pytest.approx(tuple(Rotation.from_quat([att.q2, att.q3, att.q4, att.q1]).as_euler("ZYX")), abs=1e-6)
    lp = of(msgs, "LOCAL_POSITION_NED")[-1]
    assert (lp.x, lp.y, lp.z, lp.vx, lp.vy, lp.vz) == pytest.approx((2.0, 1.0, -3.0, -0.5, 0.4, -0.6), abs=1e-6)
    imu = of(msgs, "HIGHRES_IMU")[-1]
    assert (imu.xacc, imu.yacc, imu.zacc) == pytest.approx((0.1, -0.2, -9.7), abs=1e-5)
    assert (imu.xgyro, imu.ygyro, imu.zgyro) == pytest.approx((0.01, -0.02, -0.03), abs=1e-6)
    assert (imu.xmag, imu.ymag, imu.zmag) == pytest.approx((0.2, 0.1, 0.4), abs=1e-6)
    js = of(msgs, "AH_JOINT_STATE")[-1]
    assert list(js.position) == pytest.approx([0.3, -0.4], abs=1e-6)
    assert list(js.effort) == pytest.approx([0.05, -0.06], abs=1e-6)
    so = of(msgs, "SERVO_OUTPUT_RAW")[-1]
    assert (so.servo1_raw, so.servo2_raw, so.servo3_raw, so.servo4_raw) == (1100, 1200, 1300, 1400)
    ss = of(msgs, "SYS_STATUS")[-1]
    assert ss.voltage_battery == 16000 and ss.onboard_control_sensors_health & D.MAV_SYS_STATUS_AHRS
    # USB streams at TEL_USB_HZ (100 Hz default): about 100 attitude frames in the first second
    assert 95 <= n_att_first_second <= 101


# ------------------------------------------------------------------ parameters
def test_param_list_matches_the_parameter_file(fw):
    b = Bench(fw)
    table = tunables()
    # the whole list over the radio: ~37 bytes per PARAM_VALUE in its share of 960 B/s
    msgs = b.send(RADIO, b.gcs.frame("param_request_list", 1, 1), 1.0 + 0.06 * len(table))
    vals = of(msgs, "PARAM_VALUE")
    assert len(vals) == len(table) and {v.param_count for v in vals} == {len(table)}
    assert sorted(v.param_index for v in vals) == list(range(len(table)))
    # integers are announced as INT32 (byte-wise), whatever their storage type
    types = {"real32": D.MAV_PARAM_TYPE_REAL32, "int32": D.MAV_PARAM_TYPE_INT32, "uint8": D.MAV_PARAM_TYPE_INT32}
    for v in vals:
        t = table[v.param_index]
        assert v.param_id == t["name"] and v.param_type == types[t["type"]]
        got = v.param_value if t["type"] == "real32" else int_from_bytewise(v.param_value, v.param_type)
        assert got == pytest.approx(t["default"], rel=1e-6)


def test_param_set_range_type_and_rights(fw):
    b = Bench(fw)
    g = b.gcs
    ok = of(b.send(RADIO, g.frame("param_set", 1, 1, b"FS_GCS_HOLD_S", 3.5, D.MAV_PARAM_TYPE_REAL32)), "PARAM_VALUE")
    assert ok and ok[0].param_id == "FS_GCS_HOLD_S" and ok[0].param_value == pytest.approx(3.5)
    # out of range: PARAM_VALUE echoes the unchanged value, STATUSTEXT says why
    msgs = b.send(RADIO, g.frame("param_set", 1, 1, b"FS_GCS_HOLD_S", 1000.0, D.MAV_PARAM_TYPE_REAL32))
    assert of(msgs, "PARAM_VALUE")[0].param_value == pytest.approx(3.5)
    assert "out of range" in of(msgs, "STATUSTEXT")[0].text
    for bad in (float("nan"), float("inf")):
        msgs = b.send(RADIO, g.frame("param_set", 1, 1, b"FS_GCS_HOLD_S", bad, D.MAV_PARAM_TYPE_REAL32))
        assert of(msgs, "PARAM_VALUE")[0].param_value == pytest.approx(3.5)
    msgs = b.send(RADIO, g.frame("param_set", 1, 1, b"FS_GCS_HOLD_S", 2.0, D.MAV_PARAM_TYPE_INT32))
    assert "wrong type" in of(msgs, "STATUSTEXT")[0].text
    # integer parameters travel byte-wise
    msgs = b.send(RADIO, g.frame("param_set", 1, 1, b"RADIO_BAUD", bytewise_int(19200, D.MAV_PARAM_TYPE_INT32),
                                 D.MAV_PARAM_TYPE_INT32))
    v = of(msgs, "PARAM_VALUE")[0]
    assert int_from_bytewise(v.param_value, v.param_type) == 19200
    msgs = b.send(RADIO, g.frame("param_set", 1, 1, b"RADIO_BAUD", bytewise_int(100, D.MAV_PARAM_TYPE_INT32),
                                 D.MAV_PARAM_TYPE_INT32))
    assert int_from_bytewise(of(msgs, "PARAM_VALUE")[0].param_value, D.MAV_PARAM_TYPE_INT32) == 19200
    # SIGN_RADIO may not be changed over the radio, only over USB
    one = bytewise_int(1, D.MAV_PARAM_TYPE_UINT8)
    msgs = b.send(RADIO, g.frame("param_set", 1, 1, b"SIGN_RADIO", one, D.MAV_PARAM_TYPE_UINT8))
    assert "USB only" in of(msgs, "STATUSTEXT")[0].text and b.node.param("SIGN_RADIO") == 0
    b.send(USB, g.frame("param_set", 1, 1, b"SIGN_RADIO", one, D.MAV_PARAM_TYPE_UINT8))
    assert b.node.param("SIGN_RADIO") == 1
    msgs = b.send(RADIO, g.frame("param_set", 1, 1, b"NO_SUCH_PARAM", 1.0, D.MAV_PARAM_TYPE_REAL32))
    assert not of(msgs, "PARAM_VALUE") and "no such parameter" in of(msgs, "STATUSTEXT")[0].text
    # read by name and by index
    v = of(b.send(RADIO, g.frame("param_request_read", 1, 1, b"FS_GCS_HOLD_S", -1)), "PARAM_VALUE")[0]
    assert v.param_value == pytest.approx(3.5)
    v = of(b.send(RADIO, g.frame("param_request_read", 1, 1, b"", v.param_index)), "PARAM_VALUE")[0]
    assert v.param_id == "FS_GCS_HOLD_S"


def test_params_persist_and_a_corrupt_store_falls_back_to_defaults(fw):
    b = Bench(fw)
    b.send(RADIO, b.gcs.frame("param_set", 1, 1, b"TEL_ATT_HZ", 7.0, D.MAV_PARAM_TYPE_REAL32))
    assert b.node.reboot(b.t) == 0  # loaded
    assert b.node.param("TEL_ATT_HZ") == pytest.approx(7.0)
    store = b.node.storage()
    for offset in (0, 20, 100):  # magic, a value, the key area
        saved = bytes(store)
        store[offset] = bytes([saved[offset] ^ 0x40])
        assert b.node.reboot(b.t) != 0
        assert b.node.param("TEL_ATT_HZ") == pytest.approx(4.0)  # the default from params.toml
        store[0:len(saved)] = saved
        assert b.node.reboot(b.t) == 0 and b.node.param("TEL_ATT_HZ") == pytest.approx(7.0)


# ------------------------------------------------------------------ commands
def ack(msgs, cmd):
    acks = [m for m in of(msgs, "COMMAND_ACK") if m.command == cmd]
    assert len(acks) == 1, msgs
    return acks[0].result


def test_arm_prearm_checks_disarm_mode_joints_reboot(fw):
    b = Bench(fw)
    g = b.gcs
    i = b.node.inputs
    i.est_converged = 0
    b.node.push_inputs()
    msgs = b.send(RADIO, g.command(400, 1.0))
    assert ack(msgs, 400) == D.MAV_RESULT_DENIED and "estimator" in of(msgs, "STATUSTEXT")[0].text
    b.node.healthy_inputs()
    i.throttle_pct = 30.0
    b.node.push_inputs()
    assert ack(b.send(RADIO, g.command(400, 1.0)), 400) == D.MAV_RESULT_DENIED
    b.node.healthy_inputs()
    i.sensors_healthy = 1 | 8  # accelerometer unhealthy
    b.node.push_inputs()
    assert ack(b.send(RADIO, g.command(400, 1.0)), 400) == D.MAV_RESULT_DENIED
    b.node.healthy_inputs()
    msgs = b.send(RADIO, g.command(400, 1.0), 1.2)
    assert ack(msgs, 400) == D.MAV_RESULT_ACCEPTED and b.node.outputs().armed
    assert of(msgs, "HEARTBEAT")[-1].base_mode & D.MAV_MODE_FLAG_SAFETY_ARMED
    assert ack(b.send(RADIO, g.command(D.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1.0)), 246) == D.MAV_RESULT_DENIED
    msgs = b.send(RADIO, g.command(D.MAV_CMD_DO_SET_MODE, D.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, D.AH_MODE_OFFBOARD), 1.2)
    assert ack(msgs, D.MAV_CMD_DO_SET_MODE) == D.MAV_RESULT_ACCEPTED
    assert of(msgs, "HEARTBEAT")[-1].custom_mode == D.AH_MODE_OFFBOARD
    assert ack(b.send(RADIO, g.command(D.MAV_CMD_DO_SET_MODE, 1, 17)), D.MAV_CMD_DO_SET_MODE) == D.MAV_RESULT_DENIED
    assert ack(b.send(RADIO, g.command(D.MAV_CMD_AH_SET_JOINT_TARGET, 0.5, -1.0, 0.0)),
               D.MAV_CMD_AH_SET_JOINT_TARGET) == D.MAV_RESULT_ACCEPTED
    assert list(b.node.outputs().joint_target) == pytest.approx([0.5, -1.0], abs=1e-6)
    assert ack(b.send(RADIO, g.command(D.MAV_CMD_AH_SET_JOINT_TARGET, 0.0, 3.0)),
               D.MAV_CMD_AH_SET_JOINT_TARGET) == D.MAV_RESULT_DENIED  # beyond joint 2's 120 deg
    assert list(b.node.outputs().joint_target) == pytest.approx([0.5, -1.0], abs=1e-6)
    i.airborne = 1
    b.node.push_inputs()
    assert ack(b.send(RADIO, g.command(400, 0.0)), 400) == D.MAV_RESULT_DENIED
    i.airborne = 0
    b.node.push_inputs()
    assert ack(b.send(RADIO, g.command(400, 0.0)), 400) == D.MAV_RESULT_ACCEPTED and not b.node.outputs().armed
    assert ack(b.send(RADIO, g.command(D.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1.0)), 246) == D.MAV_RESULT_ACCEPTED
    assert b.node.outputs().reboot_requested
    assert ack(b.send(RADIO, g.command(D.MAV_CMD_DO_SET_SERVO, 1.0)), D.MAV_CMD_DO_SET_SERVO) == D.MAV_RESULT_UNSUPPORTED
    # the thrust stand's motor test: one motor, percent, at most 30 s (timeout 0 stops)
    assert ack(b.send(RADIO, g.command(D.MAV_CMD_DO_MOTOR_TEST, 1.0)), D.MAV_CMD_DO_MOTOR_TEST) == D.MAV_RESULT_ACCEPTED
    assert ack(b.send(RADIO, g.command(D.MAV_CMD_DO_MOTOR_TEST, 5.0, 0, 20, 2)),
               D.MAV_CMD_DO_MOTOR_TEST) == D.MAV_RESULT_DENIED
    # a command for another system is ignored
    assert not of(b.send(RADIO, g.command(400, 1.0, target=7)), "COMMAND_ACK")


def test_position_setpoint_and_camera_pose_enter_in_enu(fw):
    b = Bench(fw)
    g = b.gcs
    mask = 0  # use position, velocity, yaw
    b.send(RADIO, g.frame("set_position_target_local_ned", 0, 1, 1, D.MAV_FRAME_LOCAL_NED, mask, 1.0, 2.0, -3.0,
                          0.1, 0.2, -0.3, 0, 0, 0, 0.25, 0))
    o = b.node.outputs()
    assert o.sp_valid and list(o.sp_pos) == pytest.approx([2.0, 1.0, 3.0]) and list(o.sp_vel) == pytest.approx([0.2, 0.1, 0.3])
    assert o.sp_yaw == pytest.approx(math.pi / 2 - 0.25)
    roll, pitch, yaw = 0.1, -0.3, 2.0
    cov = [float("nan")] * 21
    cov[0], cov[6], cov[11] = 0.01, 0.04, 0.09
    b.send(2 - 1, g.frame("vision_position_estimate", 123456, 0.5, -1.5, -2.0, roll, pitch, yaw, cov, 3))
    o = b.node.outputs()
    assert o.cam_fresh and o.cam_time_us == 123456
    assert list(o.cam_pos) == pytest.approx([-1.5, 0.5, 2.0], abs=1e-6)
    assert list(o.cam_pos_var) == pytest.approx([0.04, 0.01, 0.09], rel=1e-6)
    # the angles travel as float32: the reference uses the same rounded numbers
    ned_frd = Rotation.from_euler("ZYX", [float(np.float32(v)) for v in (yaw, pitch, roll)])
    enu_ned = Rotation.from_matrix([[0, 1, 0], [1, 0, 0], [0, 0, -1]])
    frd_flu = Rotation.from_matrix(np.diag([1.0, -1.0, -1.0]))
    ref = enu_ned * ned_frd * frd_flu
    w, x, y, z = o.cam_q
    assert (Rotation.from_quat([x, y, z, w]).inv() * ref).magnitude() < 1e-9
    b.node.clear_fresh()
    c0 = b.node.counters(USB)["rx_refused"]
    b.send(USB, g.frame("vision_position_estimate", 1, float("nan"), 0, 0, 0, 0, 0, cov, 0))
    assert not b.node.outputs().cam_fresh and b.node.counters(USB)["rx_refused"] == c0 + 1


# ------------------------------------------------------------------ HIL
def test_hil_sensor_in_actuator_controls_out_lockstep(fw):
    b = Bench(fw)
    g = b.gcs
    one = bytewise_int(1, D.MAV_PARAM_TYPE_UINT8)
    sensor = g.frame("hil_sensor", 5_000_000, 0.1, 0.2, -9.8, 0.01, 0.02, 0.03, 0.2, 0.1, 0.4, 1000.0, 0, 0, 21.0,
                     0x1FFF, 0)
    b.send(USB, sensor)
    assert not b.node.outputs().hil_fresh  # HIL mode off: refused
    b.send(RADIO, g.frame("param_set", 1, 1, b"HIL_ENABLE", one, D.MAV_PARAM_TYPE_UINT8))
    assert b.node.param("HIL_ENABLE") == 0  # USB only
    b.send(USB, g.frame("param_set", 1, 1, b"HIL_ENABLE", one, D.MAV_PARAM_TYPE_UINT8))
    b.send(RADIO, sensor)
    assert not b.node.outputs().hil_fresh  # HIL data only over USB
    for k, t_us in enumerate((6_000_000, 6_004_000, 6_008_000)):
        s = g.frame("hil_sensor", t_us, 0.1, 0.2, -9.8, 0.01, 0.02, 0.03, 0.2, 0.1, 0.4, 1000.0 + k, 0, 0, 21.0, 0x1FFF, 0)
        j = g.frame("ah_hil_joint_sensor", t_us, [0.1 * k, -0.2], [0.3, 0.4], [0.05, 0.06])
        b.send(USB, s + j, 0.001)
        o = b.node.outputs()
        assert o.hil_fresh and o.hil_joints_fresh and o.hil_time_us == t_us and o.hil_fields == 0x1FFF
        assert list(o.hil_accel) == pytest.approx([0.1, -0.2, 9.8], abs=1e-6)  # FRD -> FLU
        assert list(o.hil_gyro) == pytest.approx([0.01, -0.02, -0.03], abs=1e-6)
        assert list(o.hil_mag) == pytest.approx([0.2, -0.1, -0.4], abs=1e-6)
        assert o.hil_pressure_hpa == pytest.approx(1000.0 + k)
        assert list(o.hil_joint_pos) == pytest.approx([0.1 * k, -0.2], abs=1e-6)
        b.node.clear_fresh()
        b.node.send_hil(o.hil_time_us, [0.1, 0.2, 0.3, 0.4])
        out = [m for m in b.gcs.parse(b.node.take_tx(USB)) if m.get_type() == "HIL_ACTUATOR_CONTROLS"]
        assert len(out) == 1 and out[0].time_usec == t_us
        assert out[0].flags & D.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
        assert list(out[0].controls[:4]) == pytest.approx([0.1, 0.2, 0.3, 0.4], abs=1e-7)
        # the radio never carries HIL frames
        assert all(m.get_type() != "HIL_ACTUATOR_CONTROLS" for m in b.gcs.parse(b.node.take_tx(RADIO)))


# ------------------------------------------------------------------ failsafes
CFG = (5.0, 15.0, 14.0, 5.0)


def test_failsafe_machine_pure(fw):
    step = fw.failsafe_step
    s = 0
    # no GCS ever seen: nothing
    a, s, r, c = step(s, CFG, (100e6, 0, 0, 1, 1, 1, 16.0, 0, 0.0))
    assert (a, s) == (0, 0)
    # GCS seen at t = 10 s; silence grows
    for t, want_action, want_bits in ((14.9, 0, 0), (15.0, 1, 1), (24.9, 1, 1), (25.0, 2, 3)):
        a, s, r, c = step(s, CFG, (t * 1e6, 1, 10e6, 1, 1, 1, 16.0, 0, 0.0))
        assert (a, s) == (want_action, want_bits), t
    a, s, r, c = step(s, CFG, (25.1e6, 1, 25.05e6, 1, 1, 1, 16.0, 0, 0.0))  # heartbeat back
    assert (a, s, c) == (0, 0, 3)
    # battery: land, latched while armed even if the voltage recovers
    a, s, r, c = step(s, CFG, (30e6, 1, 30e6, 1, 1, 1, 13.9, 0, 0.0))
    assert (a, r) == (2, 4)
    a, s, r, c = step(s, CFG, (31e6, 1, 31e6, 1, 1, 1, 15.0, 0, 0.0))
    assert a == 2 and s == 4
    a, s, r, c = step(s, CFG, (32e6, 1, 32e6, 0, 0, 1, 15.0, 0, 0.0))  # disarmed: cleared
    assert (a, s) == (0, 0)
    # estimator divergence: disarm on the ground; in the air the estimator cannot be
    # trusted to land on: the levelled open-loop descent (4) (flag or ratio)
    assert step(0, CFG, (1e6, 1, 1e6, 1, 0, 1, 16.0, 1, 0.0))[0] == 3
    assert step(0, CFG, (1e6, 1, 1e6, 1, 1, 1, 16.0, 1, 0.0))[0] == 4
    assert step(0, CFG, (1e6, 1, 1e6, 1, 1, 1, 16.0, 0, 7.0))[0] == 4
    # time wraps at 2^32 us: silence is an unsigned difference
    a, s, r, c = step(0, CFG, (2.0e6, 1, 2**32 - 4.0e6, 1, 1, 1, 16.0, 0, 0.0))
    assert (a, s) == (1, 1)


def test_failsafe_in_the_node_gcs_loss_battery_estimator(fw):
    b = Bench(fw)
    g = b.gcs
    b.send(RADIO, g.heartbeat())
    t_hb = b.t
    b.send(RADIO, g.command(400, 1.0))
    b.node.inputs.airborne = 1
    b.node.push_inputs()
    assert b.node.outputs().armed
    seen = []
    while b.t - t_hb < 16.5e6:
        for m in b.run(0.1, step_us=5000)[RADIO]:
            if m.get_type() in ("HEARTBEAT", "STATUSTEXT"):
                seen.append(((b.t - t_hb) * 1e-6, m))
    modes = [(t, ah_mode(m.custom_mode)) for t, m in seen if m.get_type() == "HEARTBEAT"]  # either numbering
    first_hold = min(t for t, mode in modes if mode == D.AH_MODE_HOLD)
    first_land = min(t for t, mode in modes if mode == D.AH_MODE_LAND)
    assert 5.0 <= first_hold <= 6.1 and 15.0 <= first_land <= 16.1
    texts = [m.text for _, m in seen if m.get_type() == "STATUSTEXT"]
    assert any("GCS lost, HOLD" in t for t in texts) and any("GCS lost, LAND" in t for t in texts)
    assert of(b.run(1.1)[RADIO], "SYS_STATUS")[-1].errors_count1 == 3  # AH_FAILSAFE_GCS_HOLD | GCS_LAND
    # estimator divergence on the ground disarms
    b.node.inputs.airborne = 0
    b.node.inputs.est_diverged = 1
    b.node.push_inputs()
    msgs = b.run(1.1)[RADIO]
    assert not b.node.outputs().armed
    assert any("estimator" in m.text for m in of(msgs, "STATUSTEXT"))
    assert not of(msgs, "SYS_STATUS")[-1].onboard_control_sensors_health & D.MAV_SYS_STATUS_AHRS


def test_battery_failsafe_lands(fw):
    b = Bench(fw)
    b.send(RADIO, b.gcs.command(400, 1.0))
    b.node.inputs.airborne = 1
    b.node.inputs.batt_v = 13.5
    b.node.push_inputs()
    msgs = b.run(1.1)[RADIO]
    assert b.node.outputs().mode == D.AH_MODE_LAND and b.node.outputs().armed
    assert any("battery low" in m.text for m in of(msgs, "STATUSTEXT"))
    assert not of(msgs, "SYS_STATUS")[-1].onboard_control_sensors_health & D.MAV_SYS_STATUS_SENSOR_BATTERY
    # touchdown in LAND: disarmed after the land detector has held for 2 s
    b.node.inputs.airborne = 0
    b.node.push_inputs()
    b.run(2.5, step_us=5000)
    assert not b.node.outputs().armed


def test_message_interval_request_message_and_radio_budget(fw):
    b = Bench(fw)
    g = b.gcs
    t = {x["name"]: x["default"] for x in tunables()}
    want = t["RADIO_BAUD"] / 10 * t["TEL_RADIO_FRAC"]  # 8N1: 10 bits per byte
    assert abs(b.node.counters(RADIO)["budget_bytes_per_s"] - want) <= 1
    assert b.node.counters(USB)["budget_bytes_per_s"] == 0  # USB: unlimited
    msgs = b.send(USB, g.command(D.MAV_CMD_SET_MESSAGE_INTERVAL, D.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, 500000), 0.01)
    msgs += b.send(USB, g.command(D.MAV_CMD_SET_MESSAGE_INTERVAL, D.MAVLINK_MSG_ID_HIGHRES_IMU, -1), 0.01)
    assert [a.result for a in of(msgs, "COMMAND_ACK")] == [D.MAV_RESULT_ACCEPTED] * 2
    msgs = b.run(2.0)[USB]
    assert 3 <= len(of(msgs, "ATTITUDE_QUATERNION")) <= 5 and not of(msgs, "HIGHRES_IMU")
    assert len(of(msgs, "LOCAL_POSITION_NED")) >= 150  # the others keep TEL_USB_HZ
    msgs = b.send(RADIO, g.command(D.MAV_CMD_SET_MESSAGE_INTERVAL, D.MAVLINK_MSG_ID_HIGHRES_IMU, -1), 0.5)
    assert ack(msgs, D.MAV_CMD_SET_MESSAGE_INTERVAL) == D.MAV_RESULT_ACCEPTED
    msgs = b.send(RADIO, g.command(D.MAV_CMD_REQUEST_MESSAGE, D.MAVLINK_MSG_ID_HIGHRES_IMU), 0.5)
    assert ack(msgs, D.MAV_CMD_REQUEST_MESSAGE) == D.MAV_RESULT_ACCEPTED and len(of(msgs, "HIGHRES_IMU")) == 1
    assert ack(b.send(RADIO, g.command(D.MAV_CMD_REQUEST_MESSAGE, 99999)), D.MAV_CMD_REQUEST_MESSAGE) == \
        D.MAV_RESULT_UNSUPPORTED
    msgs = b.send(USB, g.command(D.MAV_CMD_SET_MESSAGE_INTERVAL, D.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, 0), 0.01)
    msgs = b.run(1.0)[USB]
    assert 95 <= len(of(msgs, "ATTITUDE_QUATERNION")) <= 101  # back to the default


def test_radio_never_overflows_a_small_transmit_buffer(fw):
    # a 128-byte UART buffer drained at 960 B/s while the parameter list competes with
    # telemetry: the node must never hand the link more than fits
    b = Bench(fw, kinds=(RADIO,), tx_space=[128])
    b.node.feed(RADIO, b.gcs.frame("param_request_list", 1, 1))
    got, credit, t_hb = [], 0.0, []
    for _ in range(10000):  # 10 s in 1 ms steps
        b.t += 1000
        b.node.update(b.t)
        credit += 0.96  # the UART sends 960 bytes/s
        data = b.node.take_tx(RADIO, int(credit))
        credit -= len(data)
        if not data:
            credit = min(credit, 1.0)  # an idle wire saves nothing up
        if data:
            msgs = b.gcs.parse(data)
            got += msgs
            t_hb += [b.t * 1e-6 for m in msgs if m.get_type() == "HEARTBEAT"]
    c = b.node.counters(RADIO)
    assert c["tx_overflows"] == 0
    assert len(of(got, "PARAM_VALUE")) == len(tunables())
    assert c["tx_bytes"] <= 10 * 816 + 400  # budget rate x time + one burst
    # HEARTBEAT every 1 s; at worst it waits behind one full buffer on the wire
    assert len(t_hb) >= 9 and max(b2 - a for a, b2 in zip(t_hb, t_hb[1:])) <= 1.0 + 128 / 960 + 0.002
