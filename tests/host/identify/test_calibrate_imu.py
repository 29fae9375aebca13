"""IMU rest calibration (eq 4.6-4.7): biases and noise of generated rest data, the
Allan deviation of white noise, data in motion refused, and a tlog's HIGHRES_IMU."""
from __future__ import annotations

import json

import numpy as np
import pytest

import identify_gen as gen
from aerohook.cli import main

BG = [0.0123, -0.0081, 0.0042]       # rad/s
BA = [0.085, -0.043, 0.121]          # m/s^2
SG = [0.0021, 0.0018, 0.0025]        # rad/s
SA = [0.021, 0.019, 0.028]           # m/s^2


def run(capsys, *argv):
    rc = main(list(argv))
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_biases_and_noise(tmp_path, capsys):
    csv = gen.rest(tmp_path / "rest.csv", BG, BA, SG, SA, seed=4, rate=200, seconds=60, nan_rows=3)
    rc, out, err = run(capsys, "calibrate", "imu", "--input", str(csv), "--json", "--plot", str(tmp_path / "fig"))
    assert rc == 0, err
    d = json.loads(out)
    assert np.max(np.abs(np.subtract(d["gyro_bias"], BG))) < 1e-4
    assert np.max(np.abs(np.subtract(d["accel_bias"], BA))) < 3e-3
    assert np.max(np.abs(np.divide(d["gyro_noise_std"], SG) - 1)) < 0.05
    assert np.max(np.abs(np.divide(d["accel_noise_std"], SA) - 1)) < 0.05
    assert d["skipped_nan"] == 3 and d["rate_hz"] == pytest.approx(200.0)
    assert {p.name for p in (tmp_path / "fig").iterdir()} == {"imu_rest.png", "imu_corrected.png"}


def test_the_thesis_imu_datasheet_noise(tmp_path, capsys):
    """The default LSM6DSOX noise densities (data/params.toml) at 1 kHz come back as densities."""
    from aerohook import params

    imu = params.default()["imu"]
    sg, sa = imu["gyro_noise_density"] * np.sqrt(1000.0), imu["accel_noise_density"] * np.sqrt(1000.0)
    csv = gen.rest(tmp_path / "rest.csv", BG, BA, [sg] * 3, [sa] * 3, seed=8, rate=1000, seconds=20)
    rc, out, _ = run(capsys, "calibrate", "imu", "--input", str(csv), "--json")
    d = json.loads(out)
    assert np.allclose(d["gyro_noise_density"], imu["gyro_noise_density"], rtol=0.05)
    assert np.allclose(d["accel_noise_density"], imu["accel_noise_density"], rtol=0.05)


def test_allan_deviation_of_white_noise(tmp_path, capsys):
    """White noise of density N: sigma(tau) = N / sqrt(tau), the random walk read at tau = 1 s is N."""
    rate, dens_g, dens_a = 100.0, 2e-4, 2e-3
    csv = gen.rest(tmp_path / "rest.csv", BG, BA, [dens_g * np.sqrt(rate)] * 3, [dens_a * np.sqrt(rate)] * 3,
                   seed=2, rate=rate, seconds=300)
    rc, out, err = run(capsys, "calibrate", "imu", "--input", str(csv), "--allan", "--json",
                       "--plot", str(tmp_path / "fig"))
    assert rc == 0, err
    al = json.loads(out)["allan"]
    assert np.allclose(al["gyro"]["random_walk"], dens_g, rtol=0.10)
    assert np.allclose(al["accel"]["random_walk"], dens_a, rtol=0.10)
    # no bias drift in the data: the "instability" is the white floor at the longest tau
    assert np.all(np.asarray(al["gyro"]["bias_instability"]) < dens_g)
    assert (tmp_path / "fig" / "imu_allan.png").stat().st_size > 10_000


def test_motion_is_refused(tmp_path, capsys):
    csv = gen.rest(tmp_path / "rest.csv", BG, BA, SG, SA, seed=1, seconds=30, spin=(12.0, 13.0, 0.3))
    ov = tmp_path / "v.toml"
    rc, out, err = run(capsys, "calibrate", "imu", "--input", str(csv), "--write-vehicle", str(ov), "--json")
    assert rc == 2 and "not at rest" in err and "gyroscope" in err
    assert out == "" and not ov.exists()


def test_wrong_units_are_refused(tmp_path, capsys):
    csv = gen.rest(tmp_path / "rest.csv", BG, BA, SG, SA, seconds=5, gravity=1.0)  # accel in g, not m/s^2
    rc, _, err = run(capsys, "calibrate", "imu", "--input", str(csv))
    assert rc == 2 and "not gravity" in err


def test_tlog_highres_imu(tmp_path, capsys):
    """HIGHRES_IMU is FRD: the reader turns it into FLU (the level accelerometer reads +g on z)."""
    from aerohook.mavlink.dialect import load
    from aerohook.mavlink.tlog import TlogWriter

    d = load()
    mav = d.MAVLink(None, srcSystem=1, srcComponent=1)
    rng = np.random.default_rng(0)
    with TlogWriter(tmp_path / "rest.tlog") as w:
        for k in range(2000):
            g = np.asarray(BG) + rng.normal(0, 0.002, 3)
            a = np.array([0, 0, 9.80665]) + np.asarray(BA) + rng.normal(0, 0.02, 3)
            frd = lambda v: (float(v[0]), float(-v[1]), float(-v[2]))
            m = d.MAVLink_highres_imu_message(k * 5000, *frd(a), *frd(g), 0.2, 0.0, -0.4, 1013.0, 0, 0, 25.0,
                                              0x1FFF, 0)
            w.write(m.pack(mav), 1_000_000 + k * 5000)
    rc, out, err = run(capsys, "calibrate", "imu", "--input", str(tmp_path / "rest.tlog"), "--json")
    assert rc == 0, err
    r = json.loads(out)
    assert r["source"] == "HIGHRES_IMU" and r["samples"] == 2000
    assert np.max(np.abs(np.subtract(r["gyro_bias"], BG))) < 2e-4
    assert np.max(np.abs(np.subtract(r["accel_bias"], BA))) < 3e-3


def test_tlog_raw_imu_scaled_integers(tmp_path, capsys):
    """RAW_IMU carries milli-g and milli-rad/s integers (FRD): biases come back in SI, FLU."""
    from aerohook.mavlink.dialect import load
    from aerohook.mavlink.tlog import TlogWriter

    d = load()
    mav = d.MAVLink(None, srcSystem=1, srcComponent=1)
    rng = np.random.default_rng(3)
    g0 = 9.80665
    with TlogWriter(tmp_path / "raw.tlog") as w:
        for k in range(4000):
            g = (np.asarray(BG) + rng.normal(0, 0.004, 3)) * 1e3                        # mrad/s
            a = (np.array([0, 0, g0]) + np.asarray(BA) + rng.normal(0, 0.05, 3)) / g0 * 1e3  # milli-g
            frd = lambda v: [int(round(v[0])), int(round(-v[1])), int(round(-v[2]))]
            m = d.MAVLink_raw_imu_message(k * 5000, *frd(a), *frd(g), 200, 0, -400, 0, 25)
            w.write(m.pack(mav), 1_000_000 + k * 5000)
    rc = main(["calibrate", "imu", "--input", str(tmp_path / "raw.tlog"), "--json"])
    out = capsys.readouterr().out
    assert rc == 0
    r = json.loads(out)
    assert r["source"] == "RAW_IMU"
    assert np.max(np.abs(np.subtract(r["gyro_bias"], BG))) < 2e-4
    assert np.max(np.abs(np.subtract(r["accel_bias"], BA))) < 3e-3


def test_tilted_surface_measured_level(tmp_path, capsys):
    """On a surface tilted by 5 deg, --level measured removes g along the measured direction:
    the bias along gravity comes back (the horizontal ones are not observable)."""
    tilt = np.radians(5.0)
    gdir = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
    b_along = 0.07
    rng = np.random.default_rng(9)
    n = 6000
    t = np.arange(n) / 200.0
    a = (9.80665 + b_along) * gdir + rng.normal(0, 0.02, (n, 3))
    g = np.asarray(BG) + rng.normal(0, 0.002, (n, 3))
    import identify_gen as gen2

    csv = gen2.write_csv(tmp_path / "tilt.csv", ["t_s", "gx", "gy", "gz", "ax", "ay", "az"], np.column_stack([t, g, a]))
    rc, out, err = run(capsys, "calibrate", "imu", "--input", str(csv), "--level", "measured", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert np.allclose(d["gravity_direction"], gdir, atol=1e-3)
    assert np.max(np.abs(np.asarray(d["accel_bias"]) - b_along * gdir)) < 3e-3 and d["warnings"] == []
    rc, out, _ = run(capsys, "calibrate", "imu", "--input", str(csv), "--json")   # assumed level: warned
    d = json.loads(out)
    assert d["tilt_deg"] == pytest.approx(5.0, abs=0.05) and "not level" in d["warnings"][0]
