"""The firmware's calibration unit (firmware/src/calibration) on its own, under ASan +
UBSan, fed generated data: the power-on gyro window (eq 4.6), motion rejection, the
preflight gyro / level / magnetometer jobs against numpy's means and a sphere of
known centre, NaN samples ignored, the timeout, the 32-bit clock wrapping."""
from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def driver(repo_root, tmp_path_factory):
    exe = tmp_path_factory.mktemp("calunit") / "cal_unit"
    src = [HERE / "cal_unit_driver.cpp", repo_root / "firmware" / "src" / "calibration" / "calibration.cpp"]
    subprocess.run(["g++", "-std=c++17", "-fno-exceptions", "-fno-rtti", "-Wall", "-Wextra", "-Werror", "-O1", "-g",
                    "-fsanitize=address,undefined", "-fno-sanitize-recover=all", f"-I{repo_root / 'firmware' / 'src'}",
                    *map(str, src), "-o", str(exe)], check=True, capture_output=True, text=True)
    return exe


def run(driver, lines: list[str]) -> list[str]:
    p = subprocess.run([str(driver)], input="\n".join(lines) + "\n", capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "runtime error" not in p.stderr and "Sanitizer" not in p.stderr, p.stderr
    return p.stdout.splitlines()


def report(out: list[str]) -> tuple[list[float], list[float]]:
    pon = [float(v) for v in next(ln for ln in reversed(out) if ln.startswith("pon ")).split()[1:]]
    cal = [float(v) for v in next(ln for ln in reversed(out) if ln.startswith("cal ")).split()[1:]]
    return pon, cal


def test_power_on_window_is_the_sample_mean_and_motion_restarts_it(driver):
    rng = np.random.default_rng(1)
    bias = np.array([0.011, -0.004, 0.0025])
    g = bias + 0.0005 * rng.standard_normal((1500, 3))
    g[100:200, 2] += 0.5              # a turn in the first window
    t0 = 4_294_000_000                # the 32-bit microsecond clock wraps inside the record
    lines = ["pon 1 500000 %d" % t0]
    lines += [f"g {a:.17g} {b:.17g} {c:.17g} {(t0 + 1000 * k) % 2**32}" for k, (a, b, c) in enumerate(g)]
    lines.append("g nan 0 0 0")       # ignored
    lines.append("report")
    out = run(driver, lines)
    assert [ln for ln in out if ln.startswith("closed")] == ["closed moved", "closed done"]
    pon, _ = report(out)
    # the accepted window: samples 501 .. 1001 (the first closes on the sample at 500 ms)
    closes = [k for k in range(1500) if k and (k % 501 == 0)]
    ref = g[501:1002].mean(axis=0)
    assert pon[0] == 2 and pon[4] == 1 and np.allclose(pon[1:4], ref, atol=1e-12), (pon, ref)
    assert np.max(np.abs(np.asarray(pon[1:4]) - bias)) < 1e-4   # 501 samples of 0.5 mrad/s: 2.2e-5 s.e.


def test_preflight_gyro_and_level(driver):
    rng = np.random.default_rng(2)
    g = np.array([0.02, 0.01, -0.015]) + 0.002 * rng.standard_normal((2500, 3))
    a = np.array([0.08, -0.05, 9.80665 + 0.12]) + 0.02 * rng.standard_normal((2500, 3))
    for job, want in ((1, lambda n: g[:n].mean(axis=0)), (3, lambda n: a[:n].mean(axis=0) - [0, 0, 9.80665])):
        lines = [f"start {job} 0"]
        for k in range(2500):
            lines.append("i " + " ".join(f"{v:.17g}" for v in (*g[k], *a[k])) + f" {1000 * k}")
            lines.append(f"poll {1000 * k}")
        out = run(driver, lines + ["report"])
        fin = [ln.split() for ln in out if ln.startswith("finished")]
        assert len(fin) == 1 and fin[0][1] == "2", out[-3:]           # JobState::Done
        n = 2001                                                       # 2 s at 1 kHz, the last one included
        assert np.allclose([float(v) for v in fin[0][2:5]], want(n), atol=1e-12)
        assert report(out)[1][1] == 100


def test_preflight_refuses_motion_and_tilt(driver):
    lines = ["start 1 0"] + [f"i 0 0 {0.3 if 500 < k < 700 else 0.0} 0 0 9.80665 {1000 * k}\npoll {1000 * k}"
                             for k in range(2100)]
    out = run(driver, lines)
    assert any(ln.startswith("finished 3") and "moved" in ln for ln in out)   # Failed
    tilt = np.radians(20.0)
    lines = ["start 3 0"] + [f"i 0 0 0 {9.80665 * np.sin(tilt)} 0 {9.80665 * np.cos(tilt)} {1000 * k}\npoll {1000 * k}"
                             for k in range(2100)]
    out = run(driver, lines)
    assert any(ln.startswith("finished 3") and "not level" in ln for ln in out)


def test_mag_sphere_fit_and_coverage(driver):
    rng = np.random.default_rng(3)
    centre, r = np.array([21e-6, -13e-6, 7e-6]), 47e-6
    u = rng.standard_normal((600, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    x = centre + r * u
    lines = ["start 2 0"]
    for k, v in enumerate(x):
        lines.append("m " + " ".join(f"{c:.17g}" for c in v) + f" {10000 * k}")
        lines.append(f"poll {10000 * k}")
    lines.insert(5, "m nan 1 1 20000")
    out = run(driver, lines)
    fin = [ln.split() for ln in out if ln.startswith("finished")]
    assert len(fin) == 1 and fin[0][1] == "2"
    assert np.allclose([float(v) for v in fin[0][2:5]], centre, atol=1e-12, rtol=0)
    assert float(fin[0][5]) == pytest.approx(r, rel=1e-9)
    # one side only: never enough coverage -> the timeout fails the job
    half = x[u[:, 2] > 0.3]
    lines = ["start 2 0"] + [f"m {a:.17g} {b:.17g} {c:.17g} {200000 * k}\npoll {200000 * k}"
                             for k, (a, b, c) in enumerate(half)] + ["poll 130000000", "report"]
    out = run(driver, lines)
    assert any(ln.startswith("finished 3") and "timeout" in ln for ln in out)
    assert report(out)[1][2] < 0.9
