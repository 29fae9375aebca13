"""The ``camera`` sub-command of ``aerohook calibrate`` (the calibrate command's module adds it
with ``add_camera_parser``). Nothing heavy at import or parse time: OpenCV, numpy and
matplotlib are imported by the handler."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def add_camera_parser(calib_subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = calib_subparsers.add_parser(
        "camera", help="intrinsics K and distortion from ChArUco views -> camera.yaml (OpenCV FileStorage)",
        description="Calibrate the camera from photos of a ChArUco board (print it with `aerohook vision board` "
                    "and the same arguments). Writes camera_matrix, distortion_coefficients, image_width, "
                    "image_height and rms, prints each view's error and saves a coverage plot beside --out.")
    p.add_argument("--images", type=Path, required=True, help="folder of board photos (all the same size)")
    p.add_argument("--squares", default="7x5", help="squares along x and y, e.g. 7x5 (default)")
    p.add_argument("--square-size", type=float, default=0.04, help="chessboard square side [m] (default 0.04)")
    p.add_argument("--marker-size", type=float, default=0.03, help="marker side inside a square [m] (default 0.03)")
    p.add_argument("--dict", default="DICT_4X4_50", help="ArUco dictionary of the board (default DICT_4X4_50)")
    p.add_argument("--out", type=Path, default=Path("camera.yaml"), help="output camera.yaml")
    p.add_argument("--min-corners", type=int, default=8, help="views with fewer ChArUco corners are skipped")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=run_camera)
    return p


def run_camera(args: argparse.Namespace) -> int:
    from .dictionaries import VisionError

    try:
        return _run(args)
    except VisionError as e:
        print(f"aerohook calibrate camera: {e}", file=sys.stderr)
        return 2


def _run(args: argparse.Namespace) -> int:
    from . import calibration, camera_model

    board = calibration.make_board(calibration.parse_squares(args.squares), args.square_size, args.marker_size,
                                   args.dict)
    images = calibration.read_images(args.images)
    cal = calibration.calibrate(images, board, min_corners=args.min_corners)
    model = camera_model.CameraModel(cal.K.tolist(), cal.dist.tolist(), cal.size[0], cal.size[1], cal.rms)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    camera_model.save(model, args.out)
    plot = args.out.with_name(args.out.stem + "_coverage.png")
    calibration.coverage_plot(cal, plot)
    K = cal.K
    if args.json:
        print(json.dumps({"out": str(args.out), "rms": cal.rms, "camera_matrix": K.tolist(),
                          "distortion_coefficients": cal.dist.tolist(), "image_width": cal.size[0],
                          "image_height": cal.size[1], "per_image": cal.per_image, "skipped": cal.skipped,
                          "coverage_plot": str(plot)}))
        return 0
    for name in cal.used:
        print(f"  {name}: {cal.per_image[name]:.3f} px")
    for name, why in cal.skipped.items():
        print(f"  {name}: skipped ({why})")
    print(f"aerohook calibrate camera: {len(cal.used)} views, {len(cal.skipped)} skipped, rms {cal.rms:.3f} px; "
          f"fx {K[0, 0]:.1f} fy {K[1, 1]:.1f} cx {K[0, 2]:.1f} cy {K[1, 2]:.1f} at {cal.size[0]}x{cal.size[1]}")
    print(f"  wrote {args.out} and {plot}")
    return 0
