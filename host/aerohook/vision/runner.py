"""``aerohook vision run``: frames -> Pipeline -> the flight controller over MAVLink.

Per frame: the vehicle's attitude (ATTITUDE_QUATERNION, asked for at 20 Hz) is the prior
that resolves a single marker's two poses; the body pose goes out as
VISION_POSITION_ESTIMATE stamped with the exposure time on the vehicle's clock (TIMESYNC,
renewed every second), the covariance of vehicle_pose and the reset counter of the jump
gate; the pallet as LANDING_TARGET. HEARTBEAT at 1 Hz; a camera that stops delivering is
retried and reported in a STATUSTEXT.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from . import camera_model, marker_map, sources, vehicle_pose
from .dictionaries import VisionError
from .link import MSG_ATTITUDE_QUATERNION, CompanionLink
from .pipeline import Pipeline, mavlink_fields, pallet_fields, rotation_from_quat


class Runner:
    """The loop of ``vision run`` without the argument parsing (tests drive it directly)."""

    def __init__(self, link: CompanionLink, pipeline: Pipeline, attitude_max_age: float = 0.3) -> None:
        self.link = link
        self.pipe = pipeline
        self.attitude_max_age = attitude_max_age
        self._next_hb = 0.0
        self._next_ts = 0.0
        self._warned_sync = False
        self._started = time.monotonic()

    def housekeeping(self) -> None:
        now = time.monotonic()
        self.link.poll()
        if now >= self._next_hb:
            self._next_hb = now + 1.0
            self.link.heartbeat()
            # (re)ask for the vehicle's attitude and estimator status on this link
            self.link.request_interval(MSG_ATTITUDE_QUATERNION, 20.0)
            from ..mavlink.dialect import load  # the id is the dialect's (aerohook.xml)

            self.link.request_interval(load().MAVLINK_MSG_ID_AH_ESTIMATOR_HEALTH, 2.0)
        if now >= self._next_ts:
            self._next_ts = now + 1.0
            self.link.request_timesync()
        if not self._warned_sync and self.link.offset_ns is None and now - self._started > 5.0:
            self._warned_sync = True
            self.link.statustext("vision: no TIMESYNC reply, stamps on companion clock")

    def prior(self) -> np.ndarray | None:
        q = self.link.attitude_q
        if q is None or time.monotonic() - self.link.attitude_t > self.attitude_max_age:
            return None
        return rotation_from_quat(q)

    def frame(self, frame: sources.Frame) -> str:
        import cv2

        self.housekeeping()
        img = frame.image
        gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) if img.ndim == 3 else img
        res = self.pipe.process(gray, frame.t_mono or frame.t, self.prior())
        t_us = self.link.vehicle_time_us(frame.t_mono or frame.t)
        if res.body is not None:
            p, rpy, cov = mavlink_fields(res.body)
            self.link.send_vision(t_us, p, rpy, cov, self.pipe.reset_counter)
        if res.pallet is not None:
            p_ned, q_ned = pallet_fields(*res.pallet)
            dist = float(np.linalg.norm(res.pallet[0] - (res.body.p_W if res.body is not None else res.pallet[0])))
            self.link.send_landing_target(t_us, p_ned, q_ned, dist)
        return res.status


def main(args: argparse.Namespace) -> dict:
    from .. import params as _params

    cam = camera_model.load(args.camera)
    mmap = marker_map.load(args.map)
    if args.params is not None:
        if not args.params.is_file():
            raise VisionError(f"{args.params}: no such parameter file")
        try:
            vp = _params.load(args.params)
        except (ValueError, KeyError, OSError) as e:
            raise VisionError(f"{args.params}: {e}") from None
    else:
        vp = _params.default()
    ext = vehicle_pose.Extrinsic.from_params(vp)
    if not args.duration >= 0:
        raise VisionError("--duration must be >= 0 s")
    pipe = Pipeline(cam, mmap, ext, track=bool(getattr(args, "track", False)))
    link = CompanionLink.open(args.link)
    src = sources.open_source(args.source, fps=args.fps, loop=args.loop)
    src.on_stall = lambda text: link.statustext(f"vision: {text}")
    runner = Runner(link, pipe)
    t0 = time.monotonic()
    try:
        for frame in src:
            runner.frame(frame)
            if args.duration and time.monotonic() - t0 >= args.duration:
                break
    except KeyboardInterrupt:
        pass
    finally:
        src.close()
        link.close()
    return {**pipe.c.as_dict(), "corrupt_frames": src.corrupt, "camera_stalls": src.stalls,
            "vision_sent": link.c.vision_sent, "landing_target_sent": link.c.landing_target_sent,
            "timesync_replies": link.c.timesync_replies, "camera_fused": link.camera_fused,
            "reset_counter": pipe.reset_counter}
