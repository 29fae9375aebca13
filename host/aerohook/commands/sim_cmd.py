"""``aerohook sim``: fly the flight application with the firmware in the loop.

The firmware (firmware/src/app, built into build/host/libah_fw.so by `make fwlib`)
runs in lockstep with the simulated world in this process (aerohook.sim.sitl): its
drivers read register-level chip simulators, its Dynamixel master talks to simulated
XH430s, its PWM pulses drive simulated ESCs. The default flight (aerohook.sim.
sitl_flight) takes off from the ground, hovers at 1 m and moves the arm.

Writes DIR/summary.json (errors, realtime factor, failover / rejection counts) and
DIR/flight.tlog (the firmware's own MAVLink telemetry on its USB link). One run per
DIR (a lock file names the owner's PID); summary.json appears whole or not at all; the
tlog is DIR/flight.tlog.partial while it is written, and DIR/flight.tlog.truncated if a
write error (full disk) cut it.
``--camera [camera.yaml]`` puts the camera in the loop (aerohook.vision.sim_scenario): the
marker map rendered from the simulated pose, through the vision pipeline, into the companion
link; ``--scenario camera_flips`` is the thesis's ch. 6.5 experiment with it.
``--gcs ENDPOINT`` (repeatable: udpout:HOST:PORT, udpin:[HOST:]PORT, tcpin:[HOST:]PORT,
loopback unless a host is given) serves that link to any number of ground stations
through aerohook.gcs.router (and what they send back into the firmware);
``--realtime [X]`` paces the simulation to the wall clock (X times real time); ``--idle``
flies no script: the vehicle waits on the ground for its ground stations (docs/gcs.md).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..cli_errors import UserError, os_error_text
from ..outputs import OutputLock, StreamedFile, write_atomic


def _endpoints(specs: list[str]):
    from ..gcs.router import parse_endpoint

    try:
        return [parse_endpoint(s) for s in specs]
    except ValueError as e:
        print(f"aerohook sim: --gcs {e}", file=sys.stderr)
        raise SystemExit(2)  # a user error


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sim", help="fly the firmware in simulation (lockstep SITL)")
    p.add_argument("--duration", type=float, default=10.0, help="simulated seconds (default 10)")
    p.add_argument("--out", type=Path, default=Path("out/sim"), help="output folder (summary.json, flight.tlog)")
    p.add_argument("--no-gui", action="store_true", help="no plot window (there is none yet; accepted for scripts)")
    p.add_argument("--seed", type=int, default=0, help="seed of every random source (default 0)")
    p.add_argument("--realtime", nargs="?", type=float, const=1.0, default=None, metavar="X",
                   help="pace the simulation to the wall clock (X times real time, default 1)")
    p.add_argument("--idle", action="store_true",
                   help="no scripted flight (arming, climb, arm motion): the vehicle waits on the ground for the "
                        "ground stations of --gcs")
    p.add_argument("--gcs", metavar="ENDPOINT", action="append", default=[],
                   help="serve the firmware's USB MAVLink link to ground stations: udpout:HOST:PORT, "
                        "udpin:[HOST:]PORT (any number of GCSs), tcpin:[HOST:]PORT; repeatable; "
                        "HOST defaults to 127.0.0.1")
    p.add_argument("--hover", action="store_true", help="start in hover at 1 m instead of on the ground")
    p.add_argument("--true-state", action="store_true",
                   help="control from the true state instead of the firmware's estimator")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--fault", action="append", default=[], metavar="KIND@T",
                   help="inject a fault at T simulated seconds (repeatable): imu_lost, imu_stuck, i2c_stuck, "
                        "camera_lost, servo_lost, gcs_lost; imu_lost:IMU@T and imu_stuck:IMU@T (IMU primary or "
                        "fallback) hit one IMU only; summary.json then lists the failsafes")
    p.add_argument("--scenario", default="default",
                   choices=["default", "hover", "step", "arm_sweep", "wind_gust", "pick_and_place", "camera_flips"],
                   help="default: the firmware-in-the-loop flight above. The others run the shared_c controller "
                        "and the firmware's mission (host library) in closed loop with the world and write their "
                        "figures (the flight-control acceptance numbers) to DIR/summary.json; camera_flips: the "
                        "thesis's ch. 6.5 experiment with the camera in the loop, single-solution pose vs. the "
                        "vision pipeline")
    p.add_argument("--runs", type=int, default=None,
                   help="Monte Carlo campaign of N runs (pick_and_place: default 100; see aerohook.campaign)")
    p.add_argument("--camera", nargs="?", const="thesis", metavar="camera.yaml",
                   help="camera in the loop: render the marker map from the simulated pose (K and distortion of "
                        "camera.yaml, default the thesis camera at 1164x874), run the vision pipeline on it and feed "
                        "the firmware's companion link (aerohook.vision.sim_scenario)")
    p.add_argument("--map", type=Path, help="--camera: marker map (TOML); default a field of ground markers")
    p.add_argument("--camera-mode", choices=["pipeline", "single"], default="pipeline",
                   help="--camera: our pipeline, or the thesis's single-solution pose")
    p.add_argument("--vehicle", type=Path, metavar="FILE",
                   help="a vehicle overlay TOML (aerohook identify/calibrate --write-vehicle): the simulated vehicle "
                        "is the overlay's, and its vehicle parameters (rotor, servo constants) are set in the firmware "
                        "over MAVLink before the flight, as `aerohook param push` would (closed-loop --scenario: the "
                        "controller is set up from the overlay); not with pick_and_place")
    p.add_argument("--sitl", action="store_true",
                   help="with --scenario: fly it with the whole firmware in the loop (aerohook.sim.sitl_scenarios); "
                        "the default flight always is")
    from ..campaign.cli import add_arguments as add_campaign_arguments  # argparse only: cheap
    add_campaign_arguments(p)
    p.set_defaults(func=run)


def run_scenario(args: argparse.Namespace) -> int:
    import numpy as np

    if getattr(args, "sitl", False):
        from ..sim.sitl_scenarios import SCENARIOS
    else:
        from ..sim.scenarios_flight import SCENARIOS

    fn = SCENARIOS[args.scenario]
    kwargs = {"seed": args.seed}
    if getattr(args, "vehicle", None) is not None:
        if args.scenario == "pick_and_place":
            raise SystemExit("aerohook sim: pick_and_place perturbs the default vehicle (Monte Carlo); "
                             "--vehicle flies the other scenarios")
        plant, fw = _vehicle(args.vehicle)
        # with the firmware in the loop the identified constants go in as parameters; the
        # closed loop's controller is set up from the overlay's vehicle itself
        kwargs["vehicle"] = (plant, fw) if getattr(args, "sitl", False) else plant
    if args.scenario == "pick_and_place":
        if args.runs < 1:
            raise SystemExit("aerohook sim: --runs must be >= 1")
        kwargs["runs"] = args.runs
    result = fn(**kwargs)

    def plain(v):
        if isinstance(v, dict):
            return {str(k): plain(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, np.generic):
            return v.item()
        return v

    summary = {"scenario": args.scenario, "seed": args.seed, "sitl": bool(getattr(args, "sitl", False)),
               **plain(result)}
    if getattr(args, "vehicle", None) is not None:
        summary["vehicle"] = str(args.vehicle)
    with OutputLock(args.out, "aerohook sim --scenario"):
        write_atomic(args.out / "summary.json", json.dumps(summary, indent=2, default=str))
    scalars = {k: v for k, v in summary.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    print(f"aerohook sim --scenario {args.scenario}: " + ", ".join(f"{k} {v:.4g}" for k, v in scalars.items()))
    print(f"  summary in {args.out / 'summary.json'}")
    return 0


def run_camera(args: argparse.Namespace) -> int:
    """The flight with the camera in the loop, or the camera_flips comparison."""
    from ..vision import camera_model, marker_map, sim_scenario
    from ..vision.dictionaries import VisionError

    if not args.duration > 0:
        raise SystemExit("aerohook sim: --duration must be > 0 seconds")
    try:
        cam = None if args.camera in (None, "thesis") else camera_model.load(args.camera)
        if cam is not None and (cam.width, cam.height) != (1164, 874):
            cam = camera_model.for_frame(cam, 1164, 874)  # the detection stream
        mmap = marker_map.load(args.map) if args.map else None
    except VisionError as e:
        print(f"aerohook sim: {e}", file=sys.stderr)
        return 2
    if args.scenario == "camera_flips":
        result = sim_scenario.camera_flips(seed=args.seed, duration=args.duration, progress=not args.no_progress)
        summary = {"scenario": "camera_flips", **result}
        lines = [f"  {m}: {r['poses_sent']} poses sent, {r['flipped_sent']} flipped, camera updates accepted "
                 f"{r['camera_accepted']} / rejected {r['camera_rejected']}, estimator attitude error rms "
                 f"{r['est_att_err_rms_deg']:.2f} deg max {r['est_att_err_max_deg']:.2f} deg, crashed {r['crashed']}"
                 for m, r in result.items()]
    else:
        r = sim_scenario.fly(args.camera_mode, args.seed, args.duration, mmap=mmap, cam=cam, plan="field",
                             progress=not args.no_progress)
        summary = {"scenario": "camera", **r}
        lines = [f"  {r['frames']} frames, {r['poses_sent']} poses sent, camera updates accepted "
                 f"{r['camera_accepted']} / rejected {r['camera_rejected']}, estimator position error max "
                 f"{r['est_pos_err_max_m'] * 1e3:.0f} mm, attitude max {r['est_att_err_max_deg']:.2f} deg"]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"aerohook sim --camera ({summary['scenario']}):")
    print("\n".join(lines))
    print(f"  summary in {args.out / 'summary.json'}")
    return 0


def _vehicle(path: Path | None):
    """(plant parameters, firmware parameters) of a vehicle overlay, or (None, {})."""
    if path is None:
        return None, {}
    from .. import params as _params
    from ..identify import InputError, vehicle_overlay

    try:
        overlay = vehicle_overlay.read(path)
        plant = _params.load_vehicle(path)
    except (InputError, ValueError) as exc:
        raise SystemExit(f"aerohook sim: --vehicle: {exc}") from None
    fw, _ = vehicle_overlay.to_params(overlay)
    # sensor calibrations describe a real sensor's errors; the simulated sensors have their own
    return plant, {k: v for k, v in fw.items() if not k.startswith("CAL_")}


def run(args: argparse.Namespace) -> int:
    from ..campaign import cli as campaign_cli
    if campaign_cli.wants_campaign(args):
        return campaign_cli.run(args)
    if getattr(args, "camera", None) is not None or getattr(args, "scenario", "default") == "camera_flips":
        return run_camera(args)
    if getattr(args, "scenario", "default") != "default":
        return run_scenario(args)
    from ..sim.sitl_faults import parse_fault

    plant, fw_params = _vehicle(getattr(args, "vehicle", None))
    if not args.duration > 0:
        raise SystemExit("aerohook sim: --duration must be > 0 seconds")
    if args.realtime is False:  # callers of run() that build the namespace by hand: off
        args.realtime = None
    if args.realtime is not None and not 0 < args.realtime < 1000:
        print("aerohook sim: --realtime X: X must be a pace between 0 and 1000 times real time", file=sys.stderr)
        raise SystemExit(2)
    args.fault_specs = [parse_fault(f) for f in getattr(args, "fault", [])]  # refused before anything is written
    with OutputLock(args.out, "aerohook sim"):
        return _run_flight(args, plant, fw_params)


class _TlogWriteError(Exception):
    """An OSError of the tlog's own writes (not of the UDP forwarding or anything else)."""

    def __init__(self, err: OSError):
        super().__init__(str(err))
        self.err = err


def _run_flight(args: argparse.Namespace, plant, fw_params: dict) -> int:
    from ..sim.sitl import LINK_USB, Sitl, SitlConfig
    from ..sim.sitl_flight import FlightPlan, fly
    from ..mavlink.tlog import FrameSplitter, TlogWriter

    tlog_file = StreamedFile(args.out / "flight.tlog")
    tlog_path = tlog_file.final
    router = None
    if args.gcs:
        from ..gcs.router import Router

        try:
            router = Router(_endpoints(args.gcs))
        except OSError as e:
            print(f"aerohook sim: --gcs: {e}", file=sys.stderr)
            raise SystemExit(2)

    try:
        tlog = TlogWriter(tlog_file.partial)
    except OSError as e:
        if router is not None:
            router.close()
        raise UserError(os_error_text(e, "cannot write")) from None
    try:
        sitl: Sitl
        frames = FrameSplitter()  # cut, not decoded: the log is read back by pymavlink anyway

        def on_tx(link: int, data: bytes, t_us: int) -> None:
            if link != LINK_USB:
                return
            try:
                for frame in frames.feed(data):
                    tlog.write(frame, t_us)
            except OSError as e:
                raise _TlogWriteError(e) from None
            if router is not None:
                router.send(data)

        def from_gcs(s: Sitl) -> None:
            for frame in router.poll():
                s.lib.ah_app_link_feed(LINK_USB, frame, len(frame))

        cfg = SitlConfig(seed=args.seed, start_on_ground=not args.hover,
                         state_source="truth" if args.true_state else "estimator", plant_params=plant,
                         params=fw_params)
        sitl = Sitl(cfg, on_tx=on_tx)
        if not sitl.setup_ok:
            raise SystemExit("aerohook sim: the flight application refused its configuration")
        summary = fly(sitl, args.duration, FlightPlan(fault_kinds=args.fault_specs, scripted=not getattr(args, "idle", False)), progress=not args.no_progress,
                      realtime=args.realtime or False, each_step=from_gcs if router is not None else None)
        summary["tlog_records"] = tlog.records
        try:
            tlog.close()
        except OSError as e:
            raise _TlogWriteError(e) from None
    except _TlogWriteError as e:  # the log cannot be trusted past here: say so in its name
        try:
            tlog.close()
        except OSError:
            pass
        kept = tlog_file.mark_truncated()
        err = OSError(e.err.errno, e.err.strerror, str(tlog_path))
        raise UserError(os_error_text(err, "cannot write") + f"; the {tlog.records} records written are in {kept}, "
                        "no summary written") from None
    except BaseException:  # interrupted or failed otherwise: the log is cut all the same
        try:
            tlog.close()
        except OSError:
            pass
        tlog_file.mark_truncated()
        raise
    finally:
        if router is not None:
            router.close()
    tlog_file.commit()
    summary["tlog"] = str(tlog_path)
    if plant is not None:
        summary["vehicle"] = {"file": str(args.vehicle), "firmware_params": fw_params}
    write_atomic(args.out / "summary.json", json.dumps(summary, indent=2))
    fmt = lambda v, unit, scale=1.0: "n/a" if v is None else f"{v * scale:.3g} {unit}"
    print(f"aerohook sim: {args.duration:g} s simulated in {summary['wall_s']:.2f} s wall "
          f"({summary['realtime_factor']:.2f}x realtime), state from the {cfg.state_source}")
    print(f"  hover position error rms {fmt(summary['position_rms_m'], 'mm', 1e3)}, "
          f"max {fmt(summary['position_max_m'], 'mm', 1e3)}; attitude rms {fmt(summary['attitude_rms_deg'], 'deg')}; "
          f"failovers {summary['sensor_failovers']}, estimator rejections {summary['estimator_rejections']}")
    print(f"  {summary['tlog_records']} telemetry frames in {tlog_path}; summary in {args.out / 'summary.json'}")
    return 0
