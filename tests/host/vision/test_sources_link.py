"""A camera that stops delivering is retried and reported in a STATUSTEXT; the companion link's
TIMESYNC arithmetic against a known clock offset; bad --link specs; the pallet's LANDING_TARGET type."""
from __future__ import annotations

import numpy as np
import pytest

from aerohook.vision import link as vlink
from aerohook.vision import sources


class FlakyCapture:
    """A VideoCapture stand-in for a live camera: frames, then ``gap`` failed reads, then frames."""

    def __init__(self, script: list[bool]) -> None:
        self.script = script

    def isOpened(self) -> bool:
        return True

    def read(self):
        ok = self.script.pop(0) if self.script else False
        return (True, np.zeros((4, 4), np.uint8)) if ok else (False, None)

    def get(self, prop):
        return 0.0

    def release(self) -> None:
        pass


def test_stalled_camera_is_retried_and_reported(monkeypatch):
    script = [True, True, False, False, True, True]
    monkeypatch.setattr(sources.VideoSource, "_open", lambda self: FlakyCapture(script))
    monkeypatch.setattr(sources.time, "sleep", lambda s: None)
    src = sources.VideoSource("v4l2:/dev/video9", device="/dev/video9", retries=5)
    said = []
    src.on_stall = said.append
    frames = []
    with pytest.raises(sources.VisionError, match="stopped delivering frames"):
        for f in src:
            frames.append(f.name)
    assert frames == [0, 1, 2, 3]              # delivered again after the stall
    assert src.stalls == 2 + 6 and len(said) == src.stalls
    assert said[0].startswith("camera v4l2:/dev/video9 stopped delivering, retry 1/5")


def test_statustext_and_timesync_over_a_loopback_link():
    lk = vlink.CompanionLink.open("serial:loop://:921600")   # pyserial's loopback: we hear ourselves
    lk.statustext("vision: camera stopped delivering")
    got = lk.rx.parse_buffer(lk.port.read(4096))
    assert got[0].get_type() == "STATUSTEXT" and got[0].text == "vision: camera stopped delivering"
    # TIMESYNC: a vehicle clock 5 s ahead of ours, 2 ms each way
    clock = [1_000_000_000]
    lk.clock = lambda: clock[0]
    lk.request_timesync()
    req = lk.rx.parse_buffer(lk.port.read(4096))[0]
    assert req.get_type() == "TIMESYNC" and req.tc1 == 0 and req.ts1 == 1_000_000_000
    clock[0] += 4_000_000
    reply = lk.mod.MAVLink_timesync_message(req.ts1 + 2_000_000 + 5_000_000_000, req.ts1)
    lk._on_timesync(reply)
    assert lk.offset_ns == 5_000_000_000
    assert lk.vehicle_time_us(2.0) == 2_000_000 + 5_000_000
    lk.close()


def test_landing_target_says_fiducial_markers_over_a_loopback_link():
    # the pallet is seen by its ArUco markers: MAVLink common's LANDING_TARGET_TYPE_VISION_FIDUCIAL (2)
    lk = vlink.CompanionLink.open("serial:loop://:921600")
    lk.send_landing_target(123_456, [1.0, 2.0, -0.5], [1.0, 0.0, 0.0, 0.0], 2.5)
    m = lk.rx.parse_buffer(lk.port.read(4096))[0]
    assert m.get_type() == "LANDING_TARGET" and m.type == 2 and m.frame == 1 and m.position_valid == 1
    assert (m.time_usec, m.x, m.y, m.z, m.distance) == (123_456, 1.0, 2.0, -0.5, 2.5)
    lk.close()


@pytest.mark.parametrize("spec", ["udp:1.2.3.4:5", "serial:/dev/ttyS0", "serial::921600", "serial:/dev/x:-3"])
def test_bad_link_specs(spec):
    with pytest.raises(vlink.VisionError, match="--link expects serial:PORT:BAUD"):
        vlink.parse_link(spec)
