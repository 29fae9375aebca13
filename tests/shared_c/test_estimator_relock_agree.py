"""A camera relock trusts the camera over a filter that has gated every frame for a
while, and fuses the frame that asked for it ungated. A marker pose taken for its
mirror solution (pi about the marker's x axis, what ah_sens_camera's flips produce)
must never be that frame: fused, it turns the estimate upside down. The relock waits
for gated frames that agree with each other; a run of them relocks by time as well as
by count, before the camera timeout at a slow camera.

The scene: a hover whose true attitude is 5 deg about x from what the filter believes,
with an attitude covariance too small to admit it (as after a gyro-bias step), the
accelerometer's specific force consistent with the true attitude, 10 Hz body poses of
the truth of which every fifth is the mirror pose (the tenth among them, the frame the
count-only relock took)."""
from __future__ import annotations

import math

import numpy as np

from aerohook.estimator import Estimator

G = 9.80665
DT = 0.002
TILT = math.radians(5.0)
Q_TRUE = np.array([math.cos(TILT / 2), math.sin(TILT / 2), 0.0, 0.0])
MIRROR = np.array([0.0, 1.0, 0.0, 0.0])     # pi about x


def qmul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    w0, x0, y0, z0 = p
    w1, x1, y1, z1 = q
    return np.array([w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1, w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
                     w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1, w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1])


def angle(p: np.ndarray, q: np.ndarray) -> float:
    return 2.0 * math.acos(min(1.0, abs(float(np.dot(p, q)))))


def test_a_mirror_pose_never_relocks_the_filter_and_the_agreeing_frames_do():
    sig0 = np.full(19, 1e-3)
    sig0[0:3] = 1e-4                         # attitude: confidently wrong
    x0 = np.zeros(19)
    x0[3:6] = (0.0, 0.0, 1.0)
    est = Estimator(q0=[1.0, 0.0, 0.0, 0.0], x0=x0, P0=sig0 ** 2)
    # hover: the specific force is the thrust, g along the true body z
    c, s = math.cos(TILT), math.sin(TILT)
    f_B = np.array([0.0, G * s, G * c])       # R(q_true)^T (0, 0, g)
    worst, frames = 0.0, 0
    for k in range(1, int(3.0 / DT) + 1):
        est.predict(np.zeros(3), f_B, DT)
        if k % 50 == 0:                       # 10 Hz
            frames += 1
            q = qmul(Q_TRUE, MIRROR) if frames % 5 == 0 else Q_TRUE
            est.update_camera(np.array([0.0, 0.0, 1.0]), q)
            worst = max(worst, angle(est.state["q"], Q_TRUE))
    assert "camera_relock" in est.faults
    # never near the mirror: the estimate went from 5 deg off to the truth, nowhere else
    assert worst < math.radians(6.0)
    assert angle(est.state["q"], Q_TRUE) < math.radians(1.0)
