"""The estimator's IMU noise model (eqs 3.87-3.90: white noise Q, bias random walk W)
against the Allan deviation of data generated with those constants: a rest record of
the gyroscope and accelerometer at 100 Hz for 40 min (seed 11) with white noise of the
LSM6DSOX datasheet densities (params.toml [imu]) and a bias that random-walks with the
configured walk. The project's Allan analysis (allantools, IEEE Std 952 read-off) must
give back both figures, and the estimator must be set up with them: its process noise
(ah_est_params_t, through ah_est_default_params) is the Allan figure, not a guess."""
from __future__ import annotations

import numpy as np
import pytest

from aerohook import params
from aerohook.identify.imu import allan

RATE = 100.0
SECONDS = 2400.0


def _rest_record(n_density: float, k_walk: float, rng: np.random.Generator) -> np.ndarray:
    dt = 1.0 / RATE
    n = int(SECONDS * RATE)
    white = rng.standard_normal((n, 1)) * n_density / np.sqrt(dt)      # eq 3.87 / 3.89, Q = N^2 / dt
    bias = np.cumsum(rng.standard_normal((n, 1)) * k_walk * np.sqrt(dt), axis=0)  # eq 3.88 / 3.90
    return white + bias


@pytest.mark.parametrize("noise,walk", [("gyro_noise_density", "gyro_bias_walk"),
                                        ("accel_noise_density", "accel_bias_walk")])
def test_allan_deviation_gives_back_the_noise_and_the_bias_walk(noise, walk):
    imu = params.default().to_dict()["imu"]
    n_density, k_walk = float(imu[noise]), float(imu[walk])
    x = _rest_record(n_density, k_walk, np.random.default_rng(11))
    al = allan(x, RATE)
    assert al["random_walk"][0] == pytest.approx(n_density, rel=0.1)
    assert al["rate_random_walk"][0] is not None
    assert al["rate_random_walk"][0] == pytest.approx(k_walk, rel=0.35)


def test_the_estimator_runs_on_those_figures():
    from aerohook.core import ffi as core
    imu = params.default().to_dict()["imu"]
    p = core.ffi.new("ah_est_params_t *")
    core.lib.ah_est_default_params(params.default().to_c(), p)
    assert p.gyro_noise_density == pytest.approx(float(imu["gyro_noise_density"]), rel=1e-12)
    assert p.gyro_bias_walk == pytest.approx(float(imu["gyro_bias_walk"]), rel=1e-12)
    assert p.accel_bias_walk == pytest.approx(float(imu["accel_bias_walk"]), rel=1e-12)
