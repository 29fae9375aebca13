"""``aerohook estimate LOG``: a tlog written with pymavlink from a kinematic truth
flight (NED/FRD on the wire) is replayed through the estimator."""
from __future__ import annotations

import argparse
import json
import math

import numpy as np
from scipy.spatial.transform import Rotation

from helpers import est_reference as ref
from aerohook.commands import estimate_cmd
from aerohook.mavlink.dialect import load
from aerohook.mavlink.tlog import TlogWriter

_FRD = np.array([1.0, -1.0, -1.0])
_W = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def _write_log(path, with_joints: bool) -> dict:
    mav = load().MAVLink(None, srcSystem=1, srcComponent=1)
    dt = 1.0 / 250.0
    tr = ref.truth_trajectory(8.0, dt)
    rng = np.random.default_rng(9)
    t0_us = 1_000_000
    with TlogWriter(path) as w:
        for k in range(len(tr["t"])):
            us = t0_us + int(round(tr["t"][k] * 1e6))
            g = _FRD * (tr["omega"][k] + rng.normal(0, 1e-3, 3))
            a = _FRD * (tr["f_B"][k] + rng.normal(0, 1e-2, 3))
            m = _FRD * ref.rot(tr["q"][k]).inv().apply([0.0, 0.2, -0.43])
            w.write(mav.highres_imu_encode(us, *a, *g, *m, 1013.0, 0.0, 0.0, 20.0, 0x1FF).pack(mav), us)
            if k % 50 == 0 and k > 0:   # camera 5 Hz, body pose in NED/FRD
                r_ned = Rotation.from_matrix(_W @ ref.rot(tr["q"][k]).as_matrix() @ np.diag(_FRD))
                yaw, pitch, roll = r_ned.as_euler("ZYX")
                p_ned = _W @ (tr["p"][k] + rng.normal(0, 0.01, 3))
                w.write(mav.vision_position_estimate_encode(us, *p_ned, roll, pitch, yaw).pack(mav), us)
            if with_joints and k % 5 == 0:
                w.write(mav.ah_joint_state_encode(us, tr["theta"][k], tr["theta_dot"][k], [0.0, 0.0],
                                                  [0.0, 0.0], 3, 3).pack(mav), us)
    return tr


def _run(tmp_path, with_joints: bool, capsys):
    log = tmp_path / "flight.tlog"
    tr = _write_log(log, with_joints)
    out = tmp_path / "est.png"
    rc = estimate_cmd.run(argparse.Namespace(log=str(log), out=str(out), no_gating=False, no_baro=False, no_mag=False))
    assert rc == 0
    res = json.loads(capsys.readouterr().out)
    assert out.is_file() and out.stat().st_size > 10_000
    return tr, res


def test_replay_tracks_the_recorded_flight(tmp_path, capsys) -> None:
    tr, res = _run(tmp_path, True, capsys)
    assert res["messages"]["VISION_POSITION_ESTIMATE"] == 40 and res["stats"]["camera"]["accepted"] >= 38
    assert res["stats"]["encoders"]["accepted"] > 300
    fin = res["final"]
    assert np.linalg.norm(np.array(fin["p"]) - tr["p"][-1]) < 0.05
    err = ref.rot(np.array(fin["q"])).inv() * ref.rot(tr["q"][-1])
    assert math.degrees(err.magnitude()) < 1.5
    assert np.abs(np.array(fin["theta"]) - tr["theta"][-1]).max() < 0.01


def test_replay_without_joint_messages(tmp_path, capsys) -> None:
    tr, res = _run(tmp_path, False, capsys)
    assert res["messages"]["AH_JOINT_STATE"] == 0 and res["stats"]["encoders"]["accepted"] == 0
    assert np.linalg.norm(np.array(res["final"]["p"]) - tr["p"][-1]) < 0.05


def test_replay_missing_file(tmp_path, capsys) -> None:
    rc = estimate_cmd.run(argparse.Namespace(log=str(tmp_path / "nope.tlog"), out=None, no_gating=False,
                                             no_baro=False, no_mag=False))
    assert rc == 2
