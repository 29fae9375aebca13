"""``aerohook calibrate mag --live LINK``: the ground station's side of the on-board
magnetometer collection (MAV_CMD_PREFLIGHT_CALIBRATION, param2 = 1).

The vehicle is asked to collect; meanwhile its raw field arrives in HIGHRES_IMU
(streamed faster for the collection with MAV_CMD_SET_MESSAGE_INTERVAL, back to the
defaults afterwards), the coverage of the directions is shown as a bar, and the
vehicle's STATUSTEXT progress is printed. When the vehicle reports the end of its
collection (or ``--duration`` runs out) the samples are fitted here (the
ellipsoid of aerohook.identify.mag: hard and soft iron) and the CAL_MAG_* parameters
are set on the vehicle (``--no-push`` keeps them on the host).
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from . import InputError
from .mag import MagResult, coverage, fit

__all__ = ["calibrate"]

MAV_CMD_PREFLIGHT_CALIBRATION = 241
MAV_CMD_SET_MESSAGE_INTERVAL = 511
HIGHRES_IMU_ID = 105
_FRD_TO_FLU = np.array([1.0, -1.0, -1.0])


def _collect(cl, args: argparse.Namespace) -> tuple[np.ndarray, list[str]]:
    from tqdm import tqdm

    d = cl.d
    rate = max(1.0, float(args.rate))
    if cl.command(MAV_CMD_SET_MESSAGE_INTERVAL, HIGHRES_IMU_ID, 1e6 / rate) != d.MAV_RESULT_ACCEPTED:
        print("warning: the vehicle refused the faster HIGHRES_IMU stream; collecting at its own rate",
              file=sys.stderr)
    res = cl.command(MAV_CMD_PREFLIGHT_CALIBRATION, 0, 1)
    if res != d.MAV_RESULT_ACCEPTED:
        raise InputError(f"the vehicle refused the magnetometer calibration (MAV_RESULT {res}): disarmed? "
                         "another calibration running? see its STATUSTEXT")
    samples: list[list[float]] = []
    notes: list[str] = []
    end = time.monotonic() + args.duration
    finished = None
    bar = tqdm(total=100, desc="coverage", unit="%", disable=args.no_progress or args.json, file=sys.stderr)
    try:
        while time.monotonic() < end and finished is None:
            m = cl._recv(["HIGHRES_IMU", "STATUSTEXT"], min(end, time.monotonic() + 0.5))
            if m is None:
                continue
            if m.get_type() == "STATUSTEXT":
                text = m.text if isinstance(m.text, str) else m.text.decode(errors="replace")
                text = text.rstrip("\x00")
                if text.startswith("Mag calibration"):
                    notes.append(text)
                    if not args.json:
                        bar.write(f"vehicle: {text}")
                    if "done" in text or "FAILED" in text:
                        finished = text
                continue
            v = np.array([m.xmag, m.ymag, m.zmag], dtype=float) * 1e-4 * _FRD_TO_FLU  # gauss FRD -> T FLU
            if np.all(np.isfinite(v)) and np.any(v != 0.0):
                samples.append(v.tolist())
                if len(samples) % 10 == 0:
                    x = np.asarray(samples)
                    c = 0.5 * (x.min(axis=0) + x.max(axis=0))   # the mid-range centre while collecting
                    bar.n = int(100 * coverage(x - c))
                    bar.refresh()
    finally:
        bar.close()
        try:
            cl.command(MAV_CMD_SET_MESSAGE_INTERVAL, HIGHRES_IMU_ID, 0)  # back to the default rates
            if finished is None:
                cl.command(MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0)         # cancel the vehicle's collection
        except Exception:  # the link may be the reason we stopped: the result still counts
            pass
    return np.asarray(samples, dtype=float).reshape(-1, 3), notes


def calibrate(args: argparse.Namespace) -> tuple[MagResult, dict]:
    """Collect over ``args.live``, fit, push; returns the fit and what happened on the vehicle."""
    from ..gcs.client import LinkTimeout, VehicleClient
    from ..mavlink.dialect import connect
    from . import vehicle_overlay

    try:
        conn = connect(args.live, baud=args.baud, source_system=255, source_component=190)
    except Exception as exc:  # a missing serial port, a bad URL
        raise InputError(f"cannot open {args.live}: {exc}") from None
    try:
        cl = VehicleClient(conn, timeout_s=args.timeout)
        try:
            cl.wait_heartbeat()
            x, notes = _collect(cl, args)
            res = fit(x, field_norm=args.field)
            pushed: dict[str, float] = {}
            if not args.no_push:
                ov = {"calibration": {"mag_offset": res.offset.tolist(), "mag_soft_iron": res.soft_iron.tolist()}}
                for name, value in vehicle_overlay.to_params(ov)[0].items():
                    pushed[name] = float(cl.set(name, value))
        except LinkTimeout as exc:
            raise InputError(f"link {args.live}: {exc}") from None
    finally:
        conn.close()
    return res, {"vehicle_notes": notes, "pushed": pushed}
