"""Lockstep SITL: the whole flight application (firmware/src/app through
build/host/libah_fw.so) flying the simulated world, its drivers reading the
register-level chip simulators, its Dynamixel master talking to simulated XH430s,
its PWM pulses decoded by simulated ESCs.

The controller's state comes from the firmware's own estimator (not the truth)
in every test here. Tolerances are physical acceptance limits for a 1 m hover
(centimetres, degrees), not numbers taken from a run.
"""
from __future__ import annotations

import math
import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook import params as ah_params
from aerohook.fw.sensors import Fault
from aerohook.sim.sitl import Sitl, SitlConfig
from aerohook.sim.sitl_flight import FlightPlan, fly
from aerohook.mavlink.tlog import read_messages

NO_ARM_MOTION = dict(arm_move_at=1e9)


@pytest.fixture(scope="module", autouse=True)
def _fwlib(make_target):
    make_target("fwlib")


def test_takes_off_and_holds_hover_on_its_own_estimator(capsys):
    sitl = Sitl(SitlConfig(seed=1))
    assert sitl.setup_ok
    t0 = time.perf_counter()
    s = fly(sitl, 6.5, FlightPlan(**NO_ARM_MOTION))
    wall = time.perf_counter() - t0
    with capsys.disabled():
        print(f"\n[sitl] {6.5 / wall:.2f} simulated s per wall s (estimator in the loop)")
    d = sitl.diag()
    # the drivers configured the simulated chips and read them every pass
    assert sitl.lsm.regs[0x10] >> 4 != 0 and sitl.lsm.regs[0x11] >> 4 != 0  # CTRL1_XL / CTRL2_G ODR set
    assert d["imu_samples"] == d["passes"] >= 6400 and d["imu_source"] == 1
    assert d["mag_updates"] > 300 and d["baro_updates"] > 100 and d["camera_updates"] > 150
    assert d["encoder_updates"] > 1000 and d["dxl_timeouts"] == 0 and d["chain_phase"] == 1
    # the controller flew on the estimate, and the estimate is close to the truth
    assert not np.array_equal(d["xi"][:3], sitl.truth.xi[:3])
    assert s["estimator_position_rms_m"] < 0.02
    assert s["estimator_attitude_rms_deg"] < 1.0
    # hover at 1 m for the last 2.6 s
    assert d["armed"] and s["hover_samples"] >= 250
    assert s["position_rms_m"] < 0.05 and s["position_max_m"] < 0.10
    assert s["attitude_max_deg"] < 3.0 and s["max_tilt_deg"] < 5.0
    assert abs(sitl.truth.xi[2] - 1.0) < 0.05
    assert s["estimator_rejections"] == 0 and d["control_errors"] == 0


def test_disarmed_means_motors_at_minimum():
    p = ah_params.default()
    sitl = Sitl(SitlConfig(seed=2))
    z0 = float(sitl.truth.xi[2])
    sitl.set_setpoint([0.0, 0.0, 1.0])  # a setpoint alone must not spin anything up
    sitl.run_for(1.5)
    d = sitl.diag()
    assert not d["armed"] and d["esc_forced_min"] == 1  # ForcedMin::Disarmed
    pulse_min = p.to_dict()["rotors"]["esc_pulse_min_us"]
    for k in range(4):
        assert float(sitl.lib.ah_app_pwm_pulse_us(k)) == pytest.approx(pulse_min, abs=0.5)
        assert float(sitl.lib.ah_app_pwm_frequency_hz(k)) == pytest.approx(400.0)
        assert sitl.escs[k].throttle() == 0.0
    assert np.all(sitl.world.rotor_w == 0.0)
    assert abs(float(sitl.truth.xi[2]) - z0) < 1e-3  # still standing on its feet
    # the ESCs themselves armed on the low pulse train (power-up sequence) but got nothing
    assert all(e.armed for e in sitl.escs)


def test_primary_imu_fault_fails_over_and_the_vehicle_keeps_flying():
    sitl = Sitl(SitlConfig(seed=4))
    plan = FlightPlan(**NO_ARM_MOTION, faults=[(4.0, "lsm", Fault.VANISH)])
    s = fly(sitl, 7.0, plan)
    d = sitl.diag()
    assert s["sensor_failovers"]["imu"] >= 1 and d["imu_source"] == 2  # MPU6050 took over
    assert d["armed"] and d["failsafe"] == 0
    # the hover phase spans the fault: still within the hover tolerance
    assert s["position_max_m"] < 0.10 and s["position_rms_m"] < 0.05
    assert abs(sitl.truth.xi[2] - 1.0) < 0.05
    assert d["predict_rejected"] <= 5  # at most the passes before the hub switched


def _short_run(seed: int) -> tuple[np.ndarray, dict]:
    sitl = Sitl(SitlConfig(seed=seed))
    fly(sitl, 2.2, FlightPlan(arm_move_at=1.5, arm_move_s=0.5))
    return np.concatenate([sitl.truth.xi, sitl.truth.nu]), sitl.diag()


def test_deterministic_for_a_seed():
    a, da = _short_run(7)
    b, db = _short_run(7)
    c, _ = _short_run(8)
    assert np.array_equal(a, b)
    assert np.array_equal(da["xi"], db["xi"]) and da["passes"] == db["passes"]
    assert not np.array_equal(a, c)


def test_telemetry_in_the_tlog_matches_the_flight(tmp_path):
    import argparse
    import json

    from aerohook.commands import sim_cmd

    args = argparse.Namespace(duration=3.5, out=tmp_path, no_gui=True, seed=5, realtime=False, gcs=None, hover=False,
                              true_state=False, no_progress=True)
    assert sim_cmd.run(args) == 0
    types = ["HEARTBEAT", "LOCAL_POSITION_NED", "ATTITUDE_QUATERNION"]
    msgs = list(read_messages(tmp_path / "flight.tlog", types))
    assert {m.get_type() for m in msgs} == set(types)
    hb = [m for m in msgs if m.get_type() == "HEARTBEAT"]
    assert hb[-1].base_mode & 128  # MAV_MODE_FLAG_SAFETY_ARMED after the arm command
    # NED down position of the last frames against the climb the summary reports (ENU up)
    summary = json.loads((tmp_path / "summary.json").read_text())
    z_enu = summary["final_position_m"][2]
    lp = [m for m in msgs if m.get_type() == "LOCAL_POSITION_NED"][-1]
    assert lp.z == pytest.approx(-z_enu, abs=0.05)
    att = [m for m in msgs if m.get_type() == "ATTITUDE_QUATERNION"][-1]
    R = Rotation.from_quat([att.q2, att.q3, att.q4, att.q1]).as_matrix()  # FRD -> NED
    assert math.degrees(math.acos(min(1.0, R[2, 2]))) < 5.0  # level within 5 degrees
    assert summary["estimator_rejections"] == 0 and summary["tlog_records"] > 100


def test_bad_setpoints_are_refused_and_change_nothing():
    sitl = Sitl(SitlConfig(seed=9))
    sitl.run_for(1.0)  # estimator converged, ESCs through their arming sequence
    with pytest.raises(ValueError):
        sitl.set_setpoint([float("nan"), 0.0, 1.0])
    with pytest.raises(ValueError):
        sitl.set_joint_target([0.0, float("inf")])
    # the C surface refuses them by itself as well
    assert sitl.lib.ah_app_set_setpoint([0.0, float("nan"), 1.0], 0.0) == 0
    assert sitl.lib.ah_app_set_joint_target([float("nan"), 0.0]) == 0
    assert sitl.lib.ah_app_set_setpoint([0.0, 0.0, 1.0], 0.0) == 1
    sitl.arm()
    sitl.run_for(1.0)
    d = sitl.diag()
    assert d["armed"] and d["control_steps"] > 400
    assert d["control_errors"] == 0 and np.all(np.isfinite(d["throttle_ctrl"]))
    assert sitl.truth.xi[2] > 0.5  # climbing towards the 1 m setpoint, not the NaN ones


def test_parameters_are_set_over_mavlink_and_refusals_are_reported():
    """SitlConfig.params goes through the firmware's PARAM_SET handling (its range checks
    from params.toml), as a ground station's would; a refused or unknown one is an error."""
    tun = {t["name"]: t for t in ah_params.default()["tunable"]}
    hb = tun["TEL_HB_HZ"]
    sitl = Sitl(SitlConfig(seed=2, params={"TEL_HB_HZ": 0.5 * (hb["min"] + hb["max"])}))
    sitl.keep_messages = True
    got = sitl.set_param("TEL_HB_HZ", hb["max"])
    assert got == pytest.approx(hb["max"])
    with pytest.raises(ValueError, match="refused"):
        sitl.set_param("TEL_HB_HZ", hb["max"] * 5.0)  # out of the declared range: echo keeps the old value
    texts = [m.text for m in sitl.received if m.get_type() == "STATUSTEXT"]
    assert any("TEL_HB_HZ" in t for t in texts), texts
    with pytest.raises(ValueError, match="unknown"):
        sitl.set_param("NO_SUCH_PARAM", 1.0)
    with pytest.raises(ValueError, match="finite"):
        sitl.set_param("TEL_HB_HZ", float("nan"))
    # the heartbeat rate really changed: count HEARTBEATs over 4 s of flight time
    start = len(sitl.received)
    sitl.run_for(4.0)
    n = sum(1 for m in sitl.received[start:] if m.get_type() == "HEARTBEAT")
    assert abs(n - 4.0 * hb["max"]) <= 1, n


def test_after_a_watchdog_reset_only_a_force_arm_spins_the_motors():
    """esc_output.h: after a watchdog reset the ESCs stay at minimum (a reset in flight must not
    spin the rotors up again by itself); a plain arm is denied and says why, the MAVLink force
    flag (param2 = 21196) clears the lockout and arms."""
    sitl = Sitl(SitlConfig(seed=3, reset_cause="watchdog"))
    sitl.keep_messages = True
    sitl.run_for(1.0)  # estimator converged: the other pre-arm checks pass
    assert sitl.diag()["esc_forced_min"] == 2  # ForcedMin::WatchdogReset

    def acks_and_texts(start):
        msgs = sitl.received[start:]
        return ([m.result for m in msgs if m.get_type() == "COMMAND_ACK" and m.command == 400],
                [m.text for m in msgs if m.get_type() == "STATUSTEXT"])

    start = len(sitl.received)
    sitl.arm(True)
    sitl.run_for(0.3)
    acks, texts = acks_and_texts(start)
    d = sitl.diag()
    assert acks == [2] and not d["armed"], (acks, texts)  # MAV_RESULT_DENIED
    assert any("watchdog" in t for t in texts), texts
    assert all(p == 1000.0 for p in d["pulse_us"])

    start = len(sitl.received)
    sitl.arm(True, force=True)
    sitl.run_for(0.3)
    acks, texts = acks_and_texts(start)
    d = sitl.diag()
    assert acks == [0] and d["armed"], (acks, texts)  # MAV_RESULT_ACCEPTED
    assert any("lockout" in t and "cleared" in t for t in texts), texts
    assert d["esc_forced_min"] == 0  # ForcedMin::None: the controller drives the ESCs


def test_unknown_reset_cause_is_refused():
    with pytest.raises(ValueError, match="reset_cause"):
        Sitl(SitlConfig(reset_cause="brownout"))


def test_parameters_persist_across_a_reboot_and_a_new_sitl_starts_from_the_defaults():
    """PARAM_SET is saved to the firmware's storage (the Teensy's EEPROM); the reboot
    command (MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, disarmed) is ACKed, the firmware comes up
    again and reads the saved value back, and applies it to the flight (ah_app_flight_config)."""
    tun = {t["name"]: t for t in ah_params.default()["tunable"]}
    default = tun["POS_P_XY"]["default"]
    new = round(0.5 * (default + tun["POS_P_XY"]["min"]), 3) or 0.5 * default
    sitl = Sitl(SitlConfig(seed=6))
    sitl.keep_messages = True
    sitl.run_for(0.5)
    assert sitl.set_param("POS_P_XY", new) == pytest.approx(new, rel=1e-6)
    start = len(sitl.received)
    sitl.reboot()
    sitl.run_for(0.5)
    acks = [m.result for m in sitl.received[start:] if m.get_type() == "COMMAND_ACK" and m.command == 246]
    assert acks == [0] and sitl.reboots() == 1  # MAV_RESULT_ACCEPTED, then one reboot
    cfg = sitl.ffi.new("ah_app_flight_config_t *")
    assert sitl.lib.ah_app_flight_config(cfg) == 1
    assert cfg.pos_p[0] == pytest.approx(new, rel=1e-6) and cfg.pos_p[1] == pytest.approx(new, rel=1e-6)
    # and it flies after the reboot: takes off on its own estimator
    s = fly(sitl, 4.0, FlightPlan(**NO_ARM_MOTION))
    assert s["armed_at_s"] is not None and abs(sitl.truth.xi[2] - 1.0) < 0.1
    # a new Sitl is a new vehicle: defaults again, unless it keeps the storage
    def pos_p(s: Sitl) -> float:
        c = s.ffi.new("ah_app_flight_config_t *")
        assert s.lib.ah_app_flight_config(c) == 1
        return c.pos_p[0]

    sitl.set_param("POS_P_XY", new)  # saved again (the flight above changed nothing)
    assert pos_p(Sitl(SitlConfig(seed=6, keep_params=True))) == pytest.approx(new, rel=1e-6)  # the same "EEPROM"
    assert pos_p(Sitl(SitlConfig(seed=6))) == pytest.approx(default, rel=1e-6)  # blank storage: defaults


def test_reboot_is_refused_while_armed():
    sitl = Sitl(SitlConfig(seed=7))
    sitl.keep_messages = True
    fly(sitl, 3.0, FlightPlan(**NO_ARM_MOTION))
    assert sitl.diag()["armed"]
    start = len(sitl.received)
    sitl.reboot()
    sitl.run_for(0.3)
    acks = [m.result for m in sitl.received[start:] if m.get_type() == "COMMAND_ACK" and m.command == 246]
    assert acks and acks[0] != 0 and sitl.reboots() == 0 and sitl.diag()["armed"]
