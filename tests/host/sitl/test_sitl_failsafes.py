"""Failsafes with the firmware in the loop: each fault injected mid-hover (3 s into a
hover at 1 m) as `aerohook sim --hover --fault KIND@T` would. Judged on the world's
truth, not on the firmware's word: the vehicle's tilt (R[2][2] of the true attitude),
its speed when a foot or the hook first touches the ground, where it ends up (on its
feet: feet 0.33 m below the CoM), and that it disarmed. Before these failsafes the
same runs flipped (about 180 deg) and hit the ground at 3.5 to 5.7 m/s."""
from __future__ import annotations

import numpy as np
import pytest

from aerohook.sim.sitl import Sitl, SitlConfig
from aerohook.sim.sitl_faults import FaultSpec
from aerohook.sim.sitl_flight import FlightPlan, fly

FEET_BELOW_COM = 0.33  # params.toml [landing_gear] feet z


@pytest.fixture(scope="module", autouse=True)
def fwlib(make_target):
    make_target("fwlib")


def hover_with(kind: str, seconds: float, at: float = 3.0) -> tuple[dict, Sitl]:
    sitl = Sitl(SitlConfig(seed=0, start_on_ground=False))
    summary = fly(sitl, seconds, FlightPlan(fault_kinds=[FaultSpec(at, kind)]))
    return summary, sitl


@pytest.mark.parametrize("kind,first_reason", [("imu_lost", "imu_lost"), ("imu_stuck", "sensor_stuck"),
                                               ("i2c_stuck", "imu_lost")])
def test_sensor_loss_levels_descends_touches_down_softly_and_disarms(kind, first_reason):
    s, sitl = hover_with(kind, 9.0)
    assert s["max_tilt_deg"] < 30.0
    assert s["touchdown_speed_mps"] is not None and s["touchdown_speed_mps"] < 1.0
    assert s["disarmed"]
    first = s["failsafes"][0]
    assert first["reason"] == first_reason and first["action"] == "level_descent"
    assert 3.0 <= first["t_s"] <= 3.1  # caught within 100 ms, long before a flip
    tr = sitl.truth
    assert tr.xi[2] == pytest.approx(FEET_BELOW_COM, abs=0.02) and bool(tr.foot_contact.all())  # on its feet
    assert np.linalg.norm(tr.nu[0:3]) < 0.05


@pytest.mark.parametrize("seed", [0, 1])
def test_both_imus_and_the_camera_lost_mid_hover_land_on_the_feet(seed):
    """Both IMUs and the camera gone at once, 3 s into the 1 m hover: no attitude source is
    left. The descent flies the hover trim on the attitude dead-reckoned from the last
    estimate, with the arm held still, the barometer's height and sink rate (it is on its
    own bus), a fast sink braked near the ground it expects (the unseen trim error tilts it
    as t^2 and drifts it as t^3), and the thrust down at the ground. Measured: at most
    5.7 deg, 0.74 m/s (seeds 0-2). Before: tipped over on touchdown in every run (about
    180 deg): the hover thrust bounced it over its feet."""
    sitl = Sitl(SitlConfig(seed=seed, start_on_ground=False))
    s = fly(sitl, 6.0, FlightPlan(fault_kinds=[FaultSpec(3.0, "imu_lost"), FaultSpec(3.0, "camera_lost")]))
    assert s["failsafes"][0]["reason"] == "imu_lost" and s["failsafes"][0]["action"] == "level_descent"
    assert s["max_tilt_deg"] < 30.0
    assert s["touchdown_speed_mps"] is not None and s["touchdown_speed_mps"] < 1.0
    assert s["disarmed"] and bool(sitl.truth.foot_contact.all())
    assert sitl.truth.xi[2] == pytest.approx(FEET_BELOW_COM, abs=0.02)


GYRO_ACCEL2 = 0x20000 | 0x40000  # MAV_SYS_STATUS_SENSOR_3D_GYRO2 | 3D_ACCEL2 (common.xml): the redundant IMU


@pytest.mark.parametrize("spec,source,told", [
    ("imu_stuck:primary", 2, "IMU: primary (LSM6DSOX) stuck"), ("imu_lost:primary", 2, "IMU: primary (LSM6DSOX) lost"),
    ("imu_stuck:fallback", 1, "IMU: fallback (MPU6050) stuck"), ("imu_lost:fallback", 1, "IMU: fallback (MPU6050) lost")])
def test_one_imu_lost_or_stuck_keeps_the_vehicle_flying_on_the_other(spec, source, told):
    """One IMU frozen or gone mid-hover (the other lives): no failsafe, the hub flies on the
    live chip (the primary's fault: a failover within 0.1 s), the hover holds where it was,
    a STATUSTEXT names the chip and SYS_STATUS shows the redundancy gone (the second
    gyro / accelerometer unhealthy, the first healthy). Before, only both IMUs could be
    faulted from the CLI, and the loss of one was told nowhere."""
    from aerohook.sim.sitl_faults import parse_fault
    sitl = Sitl(SitlConfig(seed=0, start_on_ground=False))
    sitl.keep_messages = True
    tilt, n_before = [0.0], [0]

    def each(x: Sitl) -> None:
        if x.t_us == 2_900_000:
            n_before[0] = len(x.received)
        if x.t_us >= 3_000_000 and x.t_us % 10_000 == 0:
            w, qx, qy, qz = x.truth.xi[3:7]
            tilt[0] = max(tilt[0], float(np.degrees(np.arccos(min(1.0, 1.0 - 2.0 * (qx * qx + qy * qy))))))

    s = fly(sitl, 6.0, FlightPlan(fault_kinds=[parse_fault(f"{spec}@3")]), each_step=each)
    d = sitl.diag()
    assert not s["failsafes"] and not s["disarmed"] and d["imu_source"] == source
    assert d["imu_switches"] == (1 if source == 2 else 0)
    assert tilt[0] < 3.0 and sitl.truth.xi[2] == pytest.approx(1.0, abs=0.05)
    assert np.hypot(*sitl.truth.xi[0:2]) < 0.05
    texts = [m.text for m in sitl.received[n_before[0]:] if m.get_type() == "STATUSTEXT"]
    assert any(told in t for t in texts), texts
    status = [m for m in sitl.received if m.get_type() == "SYS_STATUS"]
    before = [m for m in sitl.received[:n_before[0]] if m.get_type() == "SYS_STATUS"]
    assert before and all(m.onboard_control_sensors_health & GYRO_ACCEL2 == GYRO_ACCEL2 for m in before[-3:])
    last = status[-1]
    assert last.onboard_control_sensors_present & GYRO_ACCEL2 == GYRO_ACCEL2
    assert last.onboard_control_sensors_health & GYRO_ACCEL2 == 0
    assert last.onboard_control_sensors_health & 0x3 == 0x3  # the IMU in use: healthy


def test_camera_loss_holds_then_lands_and_disarms():
    s, sitl = hover_with("camera_lost", 15.0)
    reasons = [(e["reason"], e["action"]) for e in s["failsafes"]]
    assert reasons[0] == ("camera_lost", "hold") and 3.4 <= s["failsafes"][0]["t_s"] <= 3.6  # FS_CAM_HOLD_S 0.5
    assert reasons[1] == ("camera_lost", "land") and 7.9 <= s["failsafes"][1]["t_s"] <= 8.1  # FS_CAM_LAND_S 5
    assert s["max_tilt_deg"] < 5.0 and s["touchdown_speed_mps"] < 1.0 and s["disarmed"]
    assert sitl.truth.xi[2] == pytest.approx(FEET_BELOW_COM, abs=0.02)


def test_servo_loss_parks_the_arm_reports_and_keeps_flying():
    s, sitl = hover_with("servo_lost", 6.0)
    assert [(e["reason"], e["action"]) for e in s["failsafes"]] == [("servo_lost", "arm_safe")]
    assert 3.0 < s["failsafes"][0]["t_s"] <= 3.0 + 0.3 + 0.1  # FS_SERVO_S 0.3
    assert not s["disarmed"] and s["touchdown_speed_mps"] is None
    assert sitl.truth.xi[2] == pytest.approx(1.0, abs=0.05)  # still hovering where it was
    assert np.allclose(sitl.diag()["joint_ref"], 0.0, atol=1e-6)  # arm to the hanging pose


def test_gcs_loss_holds():
    s, _ = hover_with("gcs_lost", 9.0)
    assert [(e["reason"], e["action"]) for e in s["failsafes"]] == [("gcs_hold", "hold")]
    assert s["max_tilt_deg"] < 5.0 and not s["disarmed"]


def test_gcs_loss_holds_then_lands_and_disarms_after_its_parameters():
    """FS_GCS_HOLD_S 1 s and FS_GCS_LAND_S 3 s (set over MAVLink): the ground station's
    heartbeats stop 3 s into the hover: HOLD at 4 s, LAND at 6 s, on the ground softly and
    disarmed (the LAND controller on the healthy estimate)."""
    sitl = Sitl(SitlConfig(seed=0, start_on_ground=False, params={"FS_GCS_HOLD_S": 1.0, "FS_GCS_LAND_S": 3.0}))
    s = fly(sitl, 12.0, FlightPlan(fault_kinds=[FaultSpec(3.0, "gcs_lost")]))
    ev = [(e["reason"], e["action"]) for e in s["failsafes"]]
    assert ev[:2] == [("gcs_hold", "hold"), ("gcs_lost", "land")], ev
    assert 3.9 <= s["failsafes"][0]["t_s"] <= 4.2 and 5.9 <= s["failsafes"][1]["t_s"] <= 6.2
    assert s["max_tilt_deg"] < 5.0 and s["touchdown_speed_mps"] < 1.0 and s["disarmed"]
    assert sitl.truth.xi[2] == pytest.approx(FEET_BELOW_COM, abs=0.02)


def _aerohook(*argv: str, timeout: float = 120):
    import subprocess
    import sys
    exe = [sys.executable, "-c", "import sys; from aerohook.cli import main; sys.exit(main(sys.argv[1:]))"]
    return subprocess.run(exe + list(argv), capture_output=True, text=True, timeout=timeout)


def test_the_cli_injects_repeated_faults_and_names_the_summary_fields(tmp_path):
    import json
    r = _aerohook("sim", "--hover", "--duration", "5", "--no-progress", "--fault", "servo_lost@2",
                  "--fault", "imu_lost@3", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert {"max_tilt_deg", "touchdown_speed_mps", "disarmed", "failsafes"} <= set(s)
    assert [e["reason"] for e in s["failsafes"]][:2] == ["servo_lost", "imu_lost"]
    assert all(set(e) == {"t_s", "reason", "action"} for e in s["failsafes"])
    assert s["max_tilt_deg"] < 30.0


@pytest.mark.parametrize("spec,why", [("imu_lsot@3", "unknown kind 'imu_lsot' (did you mean 'imu_lost'?)"),
                                      ("imu_lost", "expects KIND@T"), ("imu_lost@soon", "T must be a number"),
                                      ("imu_lost@-1", "finite and >= 0")])
def test_a_bad_fault_is_refused_before_anything_is_written(tmp_path, spec, why):
    out = tmp_path / "out"
    r = _aerohook("sim", "--hover", "--fault", spec, "--out", str(out), timeout=60)
    assert r.returncode == 2 and why in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()
