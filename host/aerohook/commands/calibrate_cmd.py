"""``aerohook calibrate imu|mag|camera``: sensor calibration (thesis 4.4, 4.5).

imu     rest data (CSV or tlog) -> gyro and accelerometer biases, noise (eq 4.6-4.7),
        ``--allan``: Allan deviation (random walks, bias instability)
mag     magnetometer samples (CSV or tlog) -> hard-iron offset and soft-iron matrix;
        ``--live LINK``: the vehicle collects them (MAV_CMD_PREFLIGHT_CALIBRATION)
        while you turn it, with a coverage display
camera  ChArUco intrinsics (aerohook.vision)
"""
from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    from ..identify.report import add_output_args

    p = sub.add_parser("calibrate", help="calibrate the IMU, magnetometer or camera (thesis 4.4-4.5)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ps = p.add_subparsers(dest="calibrate_cmd", metavar="SENSOR", required=True)

    a = ps.add_parser("imu", help="gyro / accelerometer biases and noise from data at rest (eq 4.6-4.7)",
                      description="Rest data: a CSV with columns t_s [s], gx gy gz [rad/s], ax ay az [m/s^2] "
                                  "(FLU body axes, level: gravity reads +g on z), or a .tlog with HIGHRES_IMU / "
                                  "RAW_IMU. Refused when the data shows motion.")
    a.add_argument("--input", type=Path, metavar="rest.csv|flight.tlog", required=True)
    a.add_argument("--allan", action="store_true", help="Allan deviation (allantools) with its plot")
    a.add_argument("--gravity", type=float, default=9.80665, help="local gravity [m/s^2] (default 9.80665)")
    a.add_argument("--level", choices=["z", "measured"], default="z",
                   help="z: the IMU sat level, gravity is removed on +z (every axis gets its bias); measured: the "
                        "surface was not level, gravity is removed along the measured direction (only the bias "
                        "along gravity is observable)")
    add_output_args(a)
    a.set_defaults(func=run_imu)

    a = ps.add_parser("mag", help="magnetometer hard- and soft-iron calibration (ellipsoid fit)",
                      description="Samples while the vehicle is turned through every orientation: a CSV with "
                                  "columns t_s, mx my mz, or a .tlog (HIGHRES_IMU / RAW_IMU). Output: offset and "
                                  "soft_iron with calibrated = soft_iron @ (raw - offset).")
    src = a.add_mutually_exclusive_group(required=True)
    src.add_argument("--input", type=Path, metavar="mag.csv|flight.tlog")
    src.add_argument("--live", metavar="LINK", help="drive the on-board collection over LINK (pymavlink URL)")
    a.add_argument("--unit", default="T", help="unit of the CSV's mx my mz: T, uT, gauss, mgauss, nT (default T)")
    a.add_argument("--field", type=float, metavar="TESLA",
                   help="local field magnitude [T] for the calibrated sphere (default: keep the sensor's scale)")
    a.add_argument("--duration", type=float, default=120.0,
                   help="--live: longest collection [s] (default 120; it ends when the vehicle reports its end)")
    a.add_argument("--rate", type=float, default=10.0,
                   help="--live: HIGHRES_IMU rate asked for during the collection [Hz] (default 10: fits the radio)")
    a.add_argument("--no-push", action="store_true", help="--live: do not set CAL_MAG_* on the vehicle")
    a.add_argument("--baud", type=int, default=57600, help="--live: serial baud rate")
    a.add_argument("--timeout", type=float, default=5.0, help="--live: seconds to wait for the vehicle")
    a.add_argument("--no-progress", action="store_true", help="--live: no coverage display")
    add_output_args(a)
    a.set_defaults(func=run_mag)

    try:
        from ..vision.calibrate_cli import add_camera_parser
    except ImportError:
        pass
    else:
        add_camera_parser(ps)


def run_imu(args: argparse.Namespace) -> int:
    from ..identify import imu, report

    def go() -> int:
        import numpy as np

        if not (np.isfinite(args.gravity) and 9.7 < args.gravity < 9.9):
            raise imu.InputError(f"--gravity {args.gravity} m/s^2 is not the Earth's (9.7-9.9)")
        t, g, a, skipped, source = imu.load_rest(args.input)
        res = imu.rest_calibration(t, g, a, gravity=args.gravity, skipped_nan=skipped, level=args.level)
        if args.allan:
            res.allan = {"gyro": imu.allan(g, res.rate_hz), "accel": imu.allan(a, res.rate_hz)}
        d = res.to_dict()
        d["source"] = source
        ov = {"calibration": {"gyro_bias": d["gyro_bias"], "accel_bias": d["accel_bias"],
                              "gyro_noise_std": d["gyro_noise_std"], "accel_noise_std": d["accel_noise_std"]},
              "imu": {"gyro_noise_density": float(np.mean(d["gyro_noise_density"])),
                      "accel_noise_density": float(np.mean(d["accel_noise_density"]))}}

        def plot(out: Path):
            from ..identify import plots

            return plots.imu(res, t, g, a, out)
        return report.emit(args, d, imu.describe(res), plot, ov, f"IMU from {args.input} (aerohook calibrate imu)")

    return report.run_guarded("aerohook calibrate imu", go)


def run_mag(args: argparse.Namespace) -> int:
    from ..identify import mag, report

    def go() -> int:
        if args.field is not None and not 1e-6 < args.field < 1e-3:
            raise mag.InputError(f"--field {args.field} T is not an Earth field (25e-6 to 65e-6 T)")
        extra: dict = {}
        if args.live:
            from ..identify import mag_live

            if not args.duration > 0:
                raise mag.InputError("--duration must be > 0 s")
            res, extra = mag_live.calibrate(args)
            source = f"live {args.live}"
        else:
            x, skipped, source = mag.load_mag(args.input, args.unit)
            res = mag.fit(x, field_norm=args.field, skipped_nan=skipped)
        d = res.to_dict()
        d["source"] = source
        d.update(extra)
        ov = {"calibration": {"mag_offset": d["offset"], "mag_soft_iron": d["soft_iron"]}}

        def plot(out: Path):
            from ..identify import plots

            return plots.mag(res, out)
        return report.emit(args, d, mag.describe(res), plot, ov,
                           f"magnetometer from {source} (aerohook calibrate mag)")

    return report.run_guarded("aerohook calibrate mag", go)
