"""aerohook.rotation's Euler angles (the one Euler convention on the Python side:
(roll, pitch, yaw), R = Rz(yaw) Ry(pitch) Rx(roll)) against scipy's Rotation with
the intrinsic "ZYX" sequence, which states the same convention independently."""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from aerohook import rotation as R

RNG = np.random.default_rng(20261220)


def scipy_quat(r: Rotation) -> np.ndarray:
    x, y, z, w = np.moveaxis(r.as_quat(), -1, 0)  # scipy stores [x, y, z, w]
    return np.stack([w, x, y, z], axis=-1)


def random_rpy(n: int) -> np.ndarray:
    return np.column_stack([RNG.uniform(-np.pi, np.pi, n), RNG.uniform(-1.5, 1.5, n), RNG.uniform(-np.pi, np.pi, n)])


def test_to_euler_matches_scipy_zyx_on_random_rotations():
    r = Rotation.random(500, random_state=7)
    yaw_pitch_roll = r.as_euler("ZYX")
    got = R.to_euler(scipy_quat(r))
    assert got.shape == (500, 3)
    np.testing.assert_allclose(got, yaw_pitch_roll[:, ::-1], atol=1e-12)


def test_from_euler_and_euler_matrix_match_scipy():
    rpy = random_rpy(300)
    r = Rotation.from_euler("ZYX", rpy[:, ::-1])
    q = R.from_euler(rpy)
    sign = np.sign(np.sum(q * scipy_quat(r), axis=-1))[:, None]  # q and -q are one rotation
    np.testing.assert_allclose(q * sign, scipy_quat(r), atol=1e-14)
    np.testing.assert_allclose(R.euler_matrix(rpy), r.as_matrix(), atol=1e-14)


def test_round_trip_and_the_yaw_alone():
    rpy = random_rpy(200)
    q = R.from_euler(rpy)
    np.testing.assert_allclose(R.to_euler(q), rpy, atol=1e-12)
    np.testing.assert_allclose(R.yaw(q), rpy[:, 2], atol=1e-12)
    np.testing.assert_allclose(R.yaw(3.0 * q), rpy[:, 2], atol=1e-12)  # heading needs no unit quaternion


def test_each_angle_turns_about_its_own_axis():
    """A pure roll turns y_B towards +z, a pure pitch turns x_B towards -z, a pure yaw
    turns x_B towards +y (right-handed, body to world)."""
    a = 0.3
    for rpy, axis_B, towards_W in (([a, 0, 0], 1, [0, np.cos(a), np.sin(a)]),
                                   ([0, a, 0], 0, [np.cos(a), 0, -np.sin(a)]),
                                   ([0, 0, a], 0, [np.cos(a), np.sin(a), 0])):
        np.testing.assert_allclose(R.euler_matrix(rpy)[:, axis_B], towards_W, atol=1e-15)


def test_gimbal_lock_keeps_the_rotation():
    """At pitch = +-pi/2 only roll - yaw (or roll + yaw) is defined: the angles differ
    from the input, the rotation they describe does not."""
    for pitch in (np.pi / 2, -np.pi / 2):
        rpy = np.array([0.4, pitch, -0.7])
        back = R.to_euler(R.from_euler(rpy))
        np.testing.assert_allclose(R.euler_matrix(back), R.euler_matrix(rpy), atol=1e-7)
