"""``aerohook vision``: the vision companion (Raspberry Pi + IMX519, thesis ch. 2.4, 5.1).

    aerohook vision detect --source SRC --camera camera.yaml [--dict DICT_4X4_50] [--marker-size 0.10]
                           --out poses.jsonl [--debug-dir DIR]
    aerohook vision run    --source SRC --camera camera.yaml --map markers.toml --link serial:/dev/serial0:921600
    aerohook vision board  --out board.png [--squares 7x5 --square-size 0.04 --marker-size 0.03 --dict D --dpi 300]
    aerohook vision marker --out marker.png --id 0 [--size 0.10 --dict D --dpi 300]

Sources: a folder of images, a video file, v4l2:/dev/videoN, picamera2[:WxH]. OpenCV is
imported by the handlers only (``aerohook --help`` stays cheap).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("vision", help="vision companion: marker detection and pose, vision run (camera -> "
                                      "VISION_POSITION_ESTIMATE / LANDING_TARGET), printable board and markers")
    vs = p.add_subparsers(dest="vision_command", metavar="ACTION")

    d = vs.add_parser("detect", help="marker poses of every frame -> one JSON line per frame")
    d.add_argument("--source", required=True, help="image folder, video file, v4l2:/dev/videoN or picamera2")
    d.add_argument("--camera", type=Path, required=True, help="camera.yaml (aerohook calibrate camera)")
    d.add_argument("--dict", default="DICT_4X4_50", help="ArUco dictionary (default DICT_4X4_50)")
    d.add_argument("--marker-size", type=float, default=0.10, help="marker side, black border included [m]")
    d.add_argument("--out", type=Path, required=True, help="output JSON lines (poses.jsonl)")
    d.add_argument("--debug-dir", type=Path, help="save every frame with the detected axes drawn here")
    d.add_argument("--no-progress", action="store_true", help="no progress bar")
    d.set_defaults(func=_detect)

    r = vs.add_parser("run", help="camera -> body pose (VISION_POSITION_ESTIMATE) and pallet (LANDING_TARGET) "
                                  "over MAVLink")
    r.add_argument("--source", required=True, help="image folder, video file, v4l2:/dev/videoN or picamera2")
    r.add_argument("--camera", type=Path, required=True, help="camera.yaml")
    r.add_argument("--map", type=Path, required=True, help="marker map (TOML)")
    r.add_argument("--link", required=True, help="serial:/dev/serial0:921600, or any pyserial URL as serial:URL:BAUD")
    r.add_argument("--params", type=Path, help="vehicle parameter file for the camera->body extrinsic "
                                               "(default: the package's params.toml)")
    r.add_argument("--fps", type=float, default=0.0, help="pace a folder source to this rate (0: as fast as read)")
    r.add_argument("--loop", action="store_true", help="repeat a folder source")
    r.add_argument("--duration", type=float, default=0.0, help="stop after this many seconds (0: at the source's end)")
    r.add_argument("--track", action="store_true",
                   help="search around the markers predicted from the last frames (a full search every 15 frames)")
    r.add_argument("--json", action="store_true", help="print the final counters as JSON")
    r.set_defaults(func=_run)

    b = vs.add_parser("board", help="printable ChArUco board (PNG at --dpi) matching `calibrate camera`")
    b.add_argument("--out", type=Path, default=Path("board.png"))
    b.add_argument("--squares", default="7x5", help="squares along x and y (default 7x5)")
    b.add_argument("--square-size", type=float, default=0.04, help="square side [m] (default 0.04)")
    b.add_argument("--marker-size", type=float, default=0.03, help="marker side [m] (default 0.03)")
    b.add_argument("--dict", default="DICT_4X4_50")
    b.add_argument("--dpi", type=int, default=300)
    b.set_defaults(func=_board)

    m = vs.add_parser("marker", help="printable marker (PNG at --dpi) with its white quiet zone")
    m.add_argument("--out", type=Path, default=Path("marker.png"))
    m.add_argument("--id", type=int, default=0, help="marker id (default 0)")
    m.add_argument("--size", type=float, default=0.10, help="marker side, black border included [m] (default 0.10)")
    m.add_argument("--dict", default="DICT_4X4_50")
    m.add_argument("--dpi", type=int, default=300)
    m.set_defaults(func=_marker)
    p.set_defaults(func=lambda a: (p.print_help(), 0)[1])


def _guard(name: str, fn, args: argparse.Namespace) -> int:
    """Run a handler; bad input (VisionError) is one line on stderr and exit code 2."""
    from ..vision.dictionaries import VisionError

    try:
        return int(fn(args) or 0)
    except VisionError as e:
        print(f"aerohook vision {name}: {e}", file=sys.stderr)
        return 2


def _detect(args: argparse.Namespace) -> int:
    def go(a):
        from ..vision import detect_batch

        s = detect_batch.run(a.source, a.camera, a.dict, a.marker_size, a.out, a.debug_dir,
                             progress=not a.no_progress)
        print(f"aerohook vision detect: {s.frames} frames ({s.frames_with_marker} with a marker), {s.markers} "
              f"markers ({s.ambiguous} ambiguous), {s.rejected} rejected by reprojection error, {s.corrupt} "
              f"corrupt frames skipped{': ' + ', '.join(s.skipped) if s.skipped else ''}; wrote {a.out}")
        return 0

    return _guard("detect", go, args)


def _run(args: argparse.Namespace) -> int:
    def go(a):
        from ..vision import runner

        counts = runner.main(a)
        if a.json:
            print(json.dumps(counts))
        else:
            print("aerohook vision run: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
        return 0

    return _guard("run", go, args)


def _board(args: argparse.Namespace) -> int:
    def go(a):
        from ..vision import calibration, printing

        sq = calibration.parse_squares(a.squares)
        w, h = printing.board_png(a.out, sq, a.square_size, a.marker_size, a.dict, a.dpi)
        print(f"aerohook vision board: {a.out} ({w}x{h} px at {a.dpi} dpi = {w / a.dpi * 25.4:.1f} x "
              f"{h / a.dpi * 25.4:.1f} mm); print at 100 % and measure a square: it must be {a.square_size * 1e3:g} mm")
        return 0

    return _guard("board", go, args)


def _marker(args: argparse.Namespace) -> int:
    def go(a):
        from ..vision import printing

        w, h = printing.marker_png(a.out, a.dict, a.id, a.size, a.dpi)
        print(f"aerohook vision marker: {a.out} (id {a.id} of {a.dict}, {w}x{h} px at {a.dpi} dpi); the black "
              f"square must measure {a.size * 1e3:g} mm")
        return 0

    return _guard("marker", go, args)
