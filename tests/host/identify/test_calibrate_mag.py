"""Magnetometer ellipsoid fit: generated hard and soft iron recovered (calibrated field
on a sphere, spread < 1 %), coverage warnings and refusals, unit handling."""
from __future__ import annotations

import json

import numpy as np
import pytest

import identify_gen as gen
from aerohook.cli import main

FIELD = 48e-6  # T


def run(capsys, *argv):
    rc = main(list(argv))
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def distortion(seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    D = np.eye(3) + rng.uniform(-0.15, 0.15, (3, 3))       # soft iron (not symmetric: a rotation in it too)
    off = rng.uniform(-40e-6, 40e-6, 3)                     # hard iron
    return D, off


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hard_and_soft_iron(tmp_path, capsys, seed):
    D, off = distortion(seed)
    x = gen.mag_samples(off, D, FIELD, n=800, sigma=0.05e-6, seed=seed)
    csv = gen.mag_csv(tmp_path / "mag.csv", x, scale=1e-6)       # in microtesla
    rc, out, err = run(capsys, "calibrate", "mag", "--input", str(csv), "--unit", "uT", "--field", str(FIELD),
                       "--json", "--plot", str(tmp_path / "fig"))
    assert rc == 0, err
    d = json.loads(out)
    W, o = np.asarray(d["soft_iron"]), np.asarray(d["offset"])
    assert np.max(np.abs(o - off)) < 0.3e-6
    assert np.allclose(W, W.T)
    # W D maps the true field onto the calibrated one: a rotation (W is only known up to one)
    Q = W @ D
    assert np.max(np.abs(Q.T @ Q - np.eye(3))) < 0.01
    cal = (x - o) @ W.T
    n = np.linalg.norm(cal, axis=1)
    assert n.std() / n.mean() < 0.01 and d["spread_after"] < 0.01 < d["spread_before"]
    assert n.mean() == pytest.approx(FIELD, rel=0.005)
    assert d["coverage"] == 1.0 and d["warnings"] == []
    assert {p.name for p in (tmp_path / "fig").iterdir()} == {"mag_before_after.png", "mag_norm.png"}


def test_partial_coverage_warns_and_planar_data_is_refused(tmp_path, capsys):
    D, off = distortion(3)
    x = gen.mag_samples(off, D, FIELD, n=600, sigma=0.02e-6, seed=3, band_deg=30.0)
    rc, out, err = run(capsys, "calibrate", "mag", "--input", str(gen.mag_csv(tmp_path / "a.csv", x)), "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["coverage"] < 0.8 and "cover only" in d["warnings"][0] and "warning" in err
    x = gen.mag_samples(off, D, FIELD, n=600, sigma=0.02e-6, seed=3, band_deg=0.5)
    ov = tmp_path / "v.toml"
    rc, out, err = run(capsys, "calibrate", "mag", "--input", str(gen.mag_csv(tmp_path / "b.csv", x)),
                       "--write-vehicle", str(ov))
    assert rc == 2 and "plane" in err and not ov.exists()


def test_wrong_unit_is_refused(tmp_path, capsys):
    D, off = distortion(0)
    x = gen.mag_samples(off, D, FIELD, seed=0)
    rc, _, err = run(capsys, "calibrate", "mag", "--input", str(gen.mag_csv(tmp_path / "m.csv", x, 1e-6)))
    assert rc == 2 and "--unit" in err
