"""Frame sources behind one interface: ``open_source(spec)`` -> iterator of ``Frame``.

Specs: a folder of images (sorted by name), a video file, ``v4l2:/dev/videoN``,
``picamera2`` / ``picamera2:WxH`` (libcamera, the IMX519's supported path on the Pi) and
``sim`` (frames pushed by the camera-in-the-loop simulation). A corrupt image or video frame
is skipped and counted (``source.corrupt``), never raised; a live camera that stops
delivering is retried (``source.stalls``) and the caller is told through ``on_stall``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

from .dictionaries import VisionError

IMAGE_EXT = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm", ".webp"}
VIDEO_EXT = {".mp4", ".avi", ".mkv", ".mov", ".mjpeg", ".h264", ".webm"}


@dataclass
class Frame:
    name: str | int          # file name, or frame index for videos and cameras
    t: float                 # exposure time [s]: sensor timestamp, video position, or monotonic clock
    image: object            # numpy uint8, gray or BGR
    t_mono: float = 0.0      # host monotonic time of the exposure [s] (for TIMESYNC)


@dataclass
class Source:
    """Base: iterate for frames; counts of what was skipped."""

    spec: str
    corrupt: int = 0
    stalls: int = 0
    skipped: list = field(default_factory=list)
    on_stall: Callable[[str], None] | None = None

    def __iter__(self) -> Iterator[Frame]:  # pragma: no cover - interface
        raise NotImplementedError

    def close(self) -> None:
        pass


class FolderSource(Source):
    def __init__(self, folder: Path, fps: float = 0.0, loop: bool = False) -> None:
        super().__init__(str(folder))
        self.files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_EXT)
        if not self.files:
            raise VisionError(f"{folder}: no images ({', '.join(sorted(IMAGE_EXT))})")
        self.fps, self.loop = fps, loop

    @classmethod
    def single(cls, path: Path) -> "FolderSource":
        """One image file as a source of one frame."""
        src = cls.__new__(cls)
        Source.__init__(src, str(path))
        src.files, src.fps, src.loop = [path], 0.0, False
        return src

    def __iter__(self) -> Iterator[Frame]:
        import cv2

        t0 = time.monotonic()
        k = 0
        while True:
            for p in self.files:
                if self.fps > 0:  # paced like a camera (vision run on recorded frames)
                    delay = t0 + k / self.fps - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                img = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
                if img is None or img.size == 0 or img.dtype.kind != "u":
                    self.corrupt += 1
                    self.skipped.append(p.name)
                    continue
                if img.dtype != "uint8":
                    img = (img >> 8).astype("uint8")
                if img.ndim == 3 and img.shape[2] == 4:
                    img = cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)
                t = k / self.fps if self.fps > 0 else float(k)
                yield Frame(p.name, t, img, time.monotonic())
                k += 1
            if not self.loop:
                return


class VideoSource(Source):
    """A video file or a V4L2 device through OpenCV's VideoCapture."""

    def __init__(self, spec: str, device: str | None = None, retries: int = 5) -> None:
        super().__init__(spec)
        self.device, self.retries = device, retries
        self.cap = self._open()

    def _open(self):
        import cv2

        if self.device is not None:
            cap = cv2.VideoCapture(self.device, cv2.CAP_V4L2)
        else:
            cap = cv2.VideoCapture(self.spec)
        if not cap.isOpened():
            raise VisionError(f"{self.spec}: cannot open (no such file or device, or no codec for it)")
        return cap

    def __iter__(self) -> Iterator[Frame]:
        import cv2

        k = 0
        live = self.device is not None
        n = int(self.cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0) if not live else 0
        failures = 0
        while True:
            ok, img = self.cap.read()
            if ok and img is not None:
                failures = 0
                t = self.cap.get(cv2.CAP_PROP_POS_MSEC) * 1e-3 if not live else time.monotonic()
                yield Frame(k, t, img, time.monotonic())  # a file's frames keep their index across skipped ones
                k += 1
                continue
            if not live:
                # a frame that does not decode inside the file: skip it; the end of the file: stop
                pos = int(self.cap.get(cv2.CAP_PROP_POS_FRAMES) or 0)
                if n and pos < n - 1 and failures < 50:
                    self.corrupt += 1
                    failures += 1
                    k += 1
                    self.cap.set(cv2.CAP_PROP_POS_FRAMES, pos + 1)
                    continue
                return
            failures += 1
            self.stalls += 1
            if self.on_stall is not None:
                self.on_stall(f"camera {self.spec} stopped delivering, retry {failures}/{self.retries}")
            if failures > self.retries:
                raise VisionError(f"{self.spec}: camera stopped delivering frames ({self.retries} retries)")
            time.sleep(min(0.2 * failures, 1.0))
            self.cap.release()
            try:
                self.cap = self._open()
            except VisionError:
                pass

    def close(self) -> None:
        self.cap.release()


class Picamera2Source(Source):
    """libcamera through Picamera2: a low-resolution YUV420 detection stream (its Y plane is the gray
    image), a fixed short exposure against motion blur, and each frame's SensorTimestamp [ns, CLOCK_BOOTTIME]."""

    def __init__(self, spec: str, size: tuple[int, int] = (1164, 874), exposure_us: int = 2000,
                 gain: float = 4.0, fps: float = 30.0, retries: int = 5) -> None:
        super().__init__(spec)
        try:
            from picamera2 import Picamera2  # type: ignore[import-not-found]
        except ImportError:
            raise VisionError("picamera2 is not installed (on the Pi: pip install 'aerohook[pi]', "
                              "or apt install python3-picamera2)") from None
        self.size, self.retries = size, retries
        self.cam = Picamera2()
        cfg = self.cam.create_video_configuration(main={"size": size, "format": "YUV420"}, buffer_count=4,
                                                  controls={"FrameRate": fps})
        self.cam.configure(cfg)
        # AeEnable off: the exposure stays short whatever the light (blur = speed x exposure)
        self.cam.set_controls({"AeEnable": False, "ExposureTime": int(exposure_us), "AnalogueGain": float(gain)})
        self.cam.start()

    def __iter__(self) -> Iterator[Frame]:
        k, failures = 0, 0
        w, h = self.size
        while True:
            try:
                req = self.cam.capture_request()
                try:
                    yuv = req.make_array("main")
                    md = req.get_metadata()
                finally:
                    req.release()
            except Exception as e:  # noqa: BLE001 - libcamera raises many kinds; all mean "no frame"
                failures += 1
                self.stalls += 1
                if self.on_stall is not None:
                    self.on_stall(f"picamera2 stopped delivering ({e}), retry {failures}/{self.retries}")
                if failures > self.retries:
                    raise VisionError(f"picamera2: camera stopped delivering frames ({self.retries} retries)") from None
                time.sleep(0.2 * failures)
                continue
            failures = 0
            ts = md.get("SensorTimestamp")  # start of exposure of the first line [ns]
            exp = md.get("ExposureTime", 0)
            t = ts * 1e-9 + 0.5 * exp * 1e-6 if ts else time.monotonic()  # middle of the exposure
            yield Frame(k, t, yuv[:h, :w], t)
            k += 1

    def close(self) -> None:
        self.cam.stop()
        self.cam.close()


class PushSource(Source):
    """Frames handed over by a simulation (``push``), consumed by the pipeline (``sim``)."""

    def __init__(self) -> None:
        super().__init__("sim")
        self.queue: list[Frame] = []

    def push(self, frame: Frame) -> None:
        self.queue.append(frame)

    def __iter__(self) -> Iterator[Frame]:
        while self.queue:
            yield self.queue.pop(0)


def open_source(spec: str, fps: float = 0.0, loop: bool = False) -> Source:
    """The source named by ``spec`` (see the module doc); VisionError when it cannot be opened."""
    if spec == "sim":
        return PushSource()
    if spec.startswith("v4l2:"):
        return VideoSource(spec, device=spec[5:])
    if spec == "picamera2" or spec.startswith("picamera2:"):
        size = (1164, 874)
        if ":" in spec:
            try:
                w, h = spec.split(":", 1)[1].lower().split("x")
                size = (int(w), int(h))
            except ValueError:
                raise VisionError(f"{spec}: expected picamera2:WIDTHxHEIGHT") from None
        return Picamera2Source(spec, size=size)
    p = Path(spec)
    if p.is_dir():
        return FolderSource(p, fps=fps, loop=loop)
    if p.is_file():
        if p.suffix.lower() in IMAGE_EXT:
            return FolderSource.single(p)
        return VideoSource(str(p))
    raise VisionError(f"{spec}: no such folder, video file, v4l2:/dev/videoN or picamera2 source")

