"""The extended failsafe machine (pure, injected time) and the geofence / setpoint
limits in the node, against the rules written in failsafe.h and geofence.h: what
each cause commands, precedence, latching, the camera and fence timers; an offboard
target 1,000 km away refused with its reason in a STATUSTEXT."""
from __future__ import annotations

import pytest

from helpers.mav_helpers import D, fw, Gcs  # noqa: F401 (fw: the fixture)

RADIO, USB = 0, 1
NONE, HOLD, LAND, DISARM, LEVEL = range(5)
S = 1_000_000


@pytest.mark.parametrize("cause,bit", [("imu_lost", D.AH_FAILSAFE_IMU_LOST), ("imu_stuck", D.AH_FAILSAFE_SENSOR_STUCK),
                                       ("attitude_limit", D.AH_FAILSAFE_ATTITUDE),
                                       ("est_diverged", D.AH_FAILSAFE_ESTIMATOR)])
def test_an_untrustworthy_attitude_levels_and_descends_in_the_air_and_disarms_on_the_ground(fw, cause, bit):
    air = fw.failsafe_ext(now_us=S, armed=1, landed=0, **{cause: 1})
    assert (air["action"], air["state"], air["raised"]) == (LEVEL, bit, bit)
    # latched while armed: the sensor answering again does not end the descent
    again = fw.failsafe_ext(now_us=2 * S, armed=1, landed=0, state=air["state"])
    assert again["action"] == LEVEL and again["state"] == bit
    # the independent land detector says landed: disarm
    assert fw.failsafe_ext(now_us=3 * S, armed=1, landed=1, state=bit)["action"] == DISARM
    # disarmed: cleared
    assert fw.failsafe_ext(now_us=4 * S, armed=0, state=bit)["state"] == 0


def test_camera_loss_holds_then_lands_after_its_time(fw):
    base = dict(armed=1, landed=0, cam_seen=1, cam_last_us=10 * S, cam_hold_us=S // 2, cam_land_us=5 * S)
    assert fw.failsafe_ext(now_us=10 * S + 400_000, **base)["action"] == NONE
    hold = fw.failsafe_ext(now_us=10 * S + 500_000, **base)
    assert hold["action"] == HOLD and hold["state"] == D.AH_FAILSAFE_CAMERA
    assert fw.failsafe_ext(now_us=14 * S + 999_999, **base)["action"] == HOLD
    assert fw.failsafe_ext(now_us=15 * S, **base)["action"] == LAND
    # frames back: cleared, nothing to do
    back = fw.failsafe_ext(now_us=15 * S + 100, **{**base, "cam_last_us": 15 * S}, state=D.AH_FAILSAFE_CAMERA)
    assert (back["action"], back["cleared"]) == (NONE, D.AH_FAILSAFE_CAMERA)
    # a camera never seen is no failsafe
    assert fw.failsafe_ext(now_us=100 * S, armed=1, landed=0)["state"] == 0


def test_servo_loss_parks_the_arm_without_a_flight_action(fw):
    r = fw.failsafe_ext(now_us=S, armed=1, landed=0, servo_lost=1)
    assert (r["action"], r["arm_safe"], r["state"]) == (NONE, 1, D.AH_FAILSAFE_SERVO)


def test_fence_holds_then_lands_and_precedence(fw):
    r = fw.failsafe_ext(now_us=5 * S, armed=1, landed=0, fence_breach=1, fence_hold_us=2 * S)
    assert r["action"] == HOLD and r["fence_since_us"] == 5 * S
    r = fw.failsafe_ext(now_us=7 * S, armed=1, landed=0, fence_breach=0, fence_hold_us=2 * S, state=r["state"],
                        fence_since_us=r["fence_since_us"])
    assert r["action"] == LAND and r["state"] == D.AH_FAILSAFE_GEOFENCE  # latched: back inside, still landing
    # levelled descent wins over land, land over hold
    both = fw.failsafe_ext(now_us=S, armed=1, landed=0, imu_lost=1, batt_v=10.0, batt_low_v=14.0, cam_seen=1)
    assert both["action"] == LEVEL


class Bench:
    def __init__(self, fw):
        self.node = fw.FwMavlink((RADIO, USB))
        self.gcs, self.t = Gcs(), 0

    def send(self, link, data, seconds=0.3):
        self.node.feed(link, data)
        msgs = []
        for _ in range(int(seconds / 0.002)):
            self.t += 2000
            self.node.update(self.t)
            msgs += self.gcs.parse(self.node.take_tx(link))
        return msgs


def setpoint(g: Gcs, north: float, east: float, down: float, vn: float = 0.0, mask: int = 0b110111111000) -> bytes:
    return g.frame("set_position_target_local_ned", 0, 1, 1, D.MAV_FRAME_LOCAL_NED, mask, north, east, down,
                   vn, 0, 0, 0, 0, 0, 0, 0)


@pytest.mark.parametrize("sp,why", [
    ((1_000_000.0, 0.0, -1.0), "Setpoint refused: 1000000 m > GF_MAX_DIST 20"),
    ((0.0, 0.0, -50.0), "Setpoint refused: 50.0 m up > GF_MAX_ALT 10.0"),
])
def test_an_offboard_target_outside_the_fence_is_refused_with_the_reason(fw, sp, why):
    b = Bench(fw)
    msgs = b.send(USB, setpoint(b.gcs, *sp))
    assert why in [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
    assert not b.node.outputs().sp_valid and b.node.counters(USB)["rx_refused"] == 1


def test_a_too_fast_setpoint_is_refused_and_a_good_one_flies(fw):
    b = Bench(fw)
    msgs = b.send(USB, setpoint(b.gcs, 0, 0, -1, vn=30.0, mask=0b110111000111))  # velocity only
    assert "Setpoint refused: 30.0 m/s > GF_MAX_SPEED 3.0" in [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
    b.send(USB, setpoint(b.gcs, 5.0, 3.0, -2.0))
    assert b.node.outputs().sp_valid


def test_crossing_the_fence_holds_then_lands(fw):
    b = Bench(fw)
    b.send(USB, b.gcs.command(400, 1.0))
    b.node.inputs.airborne = 1
    b.node.inputs.pos = [25.0, 0.0, 1.0]  # 25 m east of home (ENU), beyond GF_MAX_DIST = 20 m
    b.node.push_inputs()
    msgs = b.send(USB, b.gcs.heartbeat(), 0.5)
    assert b.node.outputs().failsafe & D.AH_FAILSAFE_GEOFENCE and b.node.outputs().mode == D.AH_MODE_HOLD
    assert "Failsafe: geofence, HOLD" in [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
    sys_status = [m for m in msgs if m.get_type() == "SYS_STATUS"][-1]
    assert sys_status.errors_count1 & D.AH_FAILSAFE_GEOFENCE
    assert not sys_status.onboard_control_sensors_health & D.MAV_SYS_STATUS_GEOFENCE
    b.send(USB, b.gcs.heartbeat(), 2.0)
    assert b.node.outputs().mode == D.AH_MODE_LAND


def test_the_fence_hold_time_is_the_gf_hold_s_parameter(fw):
    """GF_HOLD_S (s, 0..60): set to 4 s over PARAM_SET, the crossed fence holds 4 s, not the
    2 s default, and then lands; out of its range it is refused and nothing changes."""
    b = Bench(fw)
    set_hold = b.gcs.frame("param_set", 1, 1, b"GF_HOLD_S", 4.0, D.MAV_PARAM_TYPE_REAL32)
    echo = [m for m in b.send(USB, set_hold) if m.get_type() == "PARAM_VALUE" and m.param_id == "GF_HOLD_S"]
    assert echo and echo[-1].param_value == pytest.approx(4.0)
    bad = b.gcs.frame("param_set", 1, 1, b"GF_HOLD_S", 600.0, D.MAV_PARAM_TYPE_REAL32)
    echo = [m for m in b.send(USB, bad) if m.get_type() == "PARAM_VALUE" and m.param_id == "GF_HOLD_S"]
    assert echo and echo[-1].param_value == pytest.approx(4.0)
    b.send(USB, b.gcs.command(400, 1.0))
    b.node.inputs.airborne = 1
    b.node.inputs.pos = [0.0, 0.0, 12.0]  # 12 m above home: beyond GF_MAX_ALT = 10 m
    b.node.push_inputs()
    b.send(USB, b.gcs.heartbeat(), 3.0)
    assert b.node.outputs().mode == D.AH_MODE_HOLD  # 3 s: still holding
    b.send(USB, b.gcs.heartbeat(), 1.2)
    assert b.node.outputs().mode == D.AH_MODE_LAND
