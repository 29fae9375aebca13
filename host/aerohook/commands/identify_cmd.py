"""``aerohook identify rotor|servo|inertia``: vehicle constants from bench data (thesis ch. 4).

rotor    thrust-stand CSV -> k_r, k_t, k_tau (eq 3.23-3.27); ``--live`` records the stand
servo    current-torque CSV -> k_m and the deadband offset iota (eq 3.39, 4.4-4.5)
inertia  CAD parts TOML -> mass, CoM and inertia of one body (eq 4.1-4.3)
Each prints its result (``--json``: one JSON object), writes the figures of thesis
ch. 4 (``--plot DIR``) and a vehicle overlay (``--write-vehicle FILE``). Bad input
is one line on stderr, exit status 2, nothing written.
"""
from __future__ import annotations

import argparse
from pathlib import Path

def register(sub: argparse._SubParsersAction) -> None:
    from ..identify.report import add_output_args

    p = sub.add_parser("identify", help="identify rotor, servo and inertia constants from bench data (thesis ch. 4)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ps = p.add_subparsers(dest="identify_cmd", metavar="WHAT", required=True)

    from ..identify.bench_logger import SAFETY, add_args

    a = ps.add_parser("rotor", help="rotor constants k_r, k_t, k_tau from thrust-stand data (eq 3.23-3.27)",
                      description="Thrust-stand CSV: columns throttle_pct [%], omega_rad_s [rad/s] or rpm, "
                                  "thrust_N, thrust_g or thrust_kgf, optional torque_Nm; repeated throttle points "
                                  "allowed, NaN rows skipped. --live records such a file on the stand through the "
                                  "vehicle (one ESC stepped through --schedule, the scale read on --readings).\n\n"
                                  + SAFETY, formatter_class=argparse.RawDescriptionHelpFormatter)
    src = a.add_mutually_exclusive_group(required=True)
    src.add_argument("--csv", type=Path, metavar="FILE", help="thrust-stand data")
    src.add_argument("--live", metavar="LINK", help="record the stand through the vehicle on LINK (read SAFETY)")
    add_args(a)
    add_output_args(a)
    a.set_defaults(func=run_rotor)

    a = ps.add_parser("servo", help="servo torque constant k_m and deadband iota (eq 3.39, 4.4-4.5)",
                      description="CSV with columns current_A [A] and torque_Nm [N m] (a performance curve or "
                                  "bench readings of one direction).")
    a.add_argument("--csv", type=Path, metavar="FILE", required=True)
    add_output_args(a)
    a.set_defaults(func=run_servo)

    a = ps.add_parser("inertia", help="mass, CoM and inertia of a body from its CAD parts (eq 4.1-4.3)",
                      description="TOML with [[parts]]: name, mass [kg], com [m, assembly frame], inertia "
                                  "[kg m^2, 3x3 about the part CoM in the part frame], rpy [rad, part -> assembly, "
                                  "R = Rz(yaw) Ry(pitch) Rx(roll)]; optional top-level body = base|link1|link2.")
    a.add_argument("--parts", type=Path, metavar="FILE", required=True)
    a.add_argument("--body", choices=["base", "link1", "link2"],
                   help="which body the parts make (for --write-vehicle; default: the file's 'body')")
    add_output_args(a)
    a.set_defaults(func=run_inertia)


def run_rotor(args: argparse.Namespace) -> int:
    from ..identify import report, rotor

    def go() -> int:
        if args.live:
            from ..identify import bench_logger

            res = rotor.identify_csv(bench_logger.record(args))
        else:
            res = rotor.identify_csv(args.csv)
        ov = {"rotors": {"k_r": res.k_r, "k_t": res.k_t, **({"k_tau": res.k_tau} if res.k_tau else {})}}

        def plot(out: Path):
            from ..identify import plots

            return plots.rotor(res, out)
        return report.emit(args, res.to_dict(), rotor.describe(res), plot, ov,
                           f"rotors from {args.csv or args.out} (aerohook identify rotor)")

    return report.run_guarded("aerohook identify rotor", go)


def run_servo(args: argparse.Namespace) -> int:
    from ..identify import report, servo

    def go() -> int:
        res = servo.identify_csv(args.csv)

        def plot(out: Path):
            from ..identify import plots

            return plots.servo(res, out)
        return report.emit(args, res.to_dict(), servo.describe(res), plot,
                           {"servo": {"k_m": res.k_m, "iota": res.iota}},
                           f"servo from {args.csv} (aerohook identify servo)")

    return report.run_guarded("aerohook identify servo", go)


def run_inertia(args: argparse.Namespace) -> int:
    from ..identify import InputError, inertia, report

    def go() -> int:
        parts, body = inertia.load_parts(args.parts)
        body = args.body or body
        res = inertia.combine(parts, body)
        ov = None
        lines = inertia.describe(res)
        if args.write_vehicle is not None:
            if body is None:
                raise InputError("--write-vehicle needs the body's name: --body base|link1|link2 "
                                 "(or body = ... in the parts file)")
            # {B} has its origin at the base CoM: the base's com is 0 by definition
            com = [0.0, 0.0, 0.0] if body == "base" else res.com.tolist()
            ov = {"bodies": [{"name": body, "mass": res.mass, "com": com, "inertia": res.inertia.tolist()}]}
            if body == "base":
                lines.append("  note: {B} is centred on the base CoM; measure the rotor positions from it")

        def plot(out: Path):
            from ..identify import plots

            return plots.inertia(res, out)
        return report.emit(args, res.to_dict(), lines, plot, ov, f"{body} from {args.parts} (aerohook identify inertia)")

    return report.run_guarded("aerohook identify inertia", go)
