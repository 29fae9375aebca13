"""``aerohook vision detect``: every frame of a source -> one JSON line of marker poses.

Line format: ``{"frame": <file name or index>, "t": <s>, "markers": [{"id", "rvec", "tvec",
"reproj_px", "ambiguous", "alt": {"rvec", "tvec", "reproj_px"}}]}``; rvec / tvec are the
marker's pose in the camera frame exactly as OpenCV's solvePnP defines them (X_C = R(rvec)
X_M + tvec, metres). Markers rejected by their reprojection error are not listed (they are
counted in the summary). The last unambiguous pose of each id in the previous frame is the
attitude prior of the next frame.
"""
from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

from .dictionaries import VisionError


@dataclass
class DetectSummary:
    frames: int = 0
    corrupt: int = 0
    skipped: list = field(default_factory=list)
    markers: int = 0
    ambiguous: int = 0
    rejected: int = 0
    frames_with_marker: int = 0


def run(source: str, camera_path: Path, dictionary: str, marker_size: float, out: Path,
        debug_dir: Path | None = None, progress: bool = True) -> DetectSummary:
    import cv2

    from . import camera_model, detect, sources

    cam = camera_model.load(camera_path)
    det = detect.MarkerDetector(cam, dictionary, marker_size)
    src = sources.open_source(source)
    if debug_dir is not None:
        debug_dir.mkdir(parents=True, exist_ok=True)
    summary = DetectSummary()
    tmp = out.with_name(out.name + ".part")  # nothing half-written under the real name
    prev: dict[int, object] = {}
    try:
        from tqdm import tqdm

        n = len(getattr(src, "files", [])) or None
        with open(tmp, "w") as fh, tqdm(total=n, unit="frame", disable=not progress, file=sys.stderr) as bar:
            for frame in src:
                img = frame.image
                gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) if img.ndim == 3 else img
                h, w = gray.shape[:2]
                if (w, h) != det.camera.size:
                    det.set_camera(camera_model.for_frame(cam, w, h))
                res = det.process(gray, priors=prev)
                prev = {m.id: cv2.Rodrigues(m.best.rvec)[0] for m in res.markers if not m.ambiguous}
                line = {"frame": frame.name, "t": float(frame.t), "markers": [m.as_json() for m in res.markers]}
                fh.write(json.dumps(line) + "\n")
                summary.frames += 1
                summary.markers += len(res.markers)
                summary.ambiguous += sum(m.ambiguous for m in res.markers)
                summary.rejected += len(res.rejected)
                summary.frames_with_marker += bool(res.markers)
                if debug_dir is not None:
                    stem = Path(str(frame.name)).stem if isinstance(frame.name, str) else f"frame_{frame.name:06d}"
                    cv2.imwrite(str(debug_dir / f"{stem}_axes.png"), detect.draw(gray, res, det.camera))
                bar.update(1)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    finally:
        src.close()
    summary.corrupt, summary.skipped = src.corrupt, list(src.skipped)
    if summary.frames == 0:
        tmp.unlink(missing_ok=True)
        raise VisionError(f"{source}: no readable frame ({summary.corrupt} corrupt)")
    tmp.replace(out)
    return summary
