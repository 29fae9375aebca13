"""``aerohook sim``: fly the flight application with the firmware in the loop.

The firmware (firmware/src/app, built into build/host/libah_fw.so by `make fwlib`)
runs in lockstep with the simulated world in this process (aerohook.sim.sitl): its
drivers read register-level chip simulators, its Dynamixel master talks to simulated
XH430s, its PWM pulses drive simulated ESCs. The default flight (aerohook.sim.
sitl_flight) takes off from the ground, hovers at 1 m and moves the arm.

Writes DIR/summary.json (errors, realtime factor, failover / rejection counts) and
DIR/flight.tlog (the firmware's own MAVLink telemetry on its USB link).
``--gcs ENDPOINT`` (repeatable: udpout:HOST:PORT, udpin:[HOST:]PORT, tcpin:[HOST:]PORT,
loopback unless a host is given) serves that link to any number of ground stations
through aerohook.gcs.router (and what they send back into the firmware);
``--realtime`` paces the simulation to the wall clock.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path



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
    p.add_argument("--realtime", action="store_true", help="pace the simulation to the wall clock")
    p.add_argument("--gcs", metavar="ENDPOINT", action="append", default=[],
                   help="serve the firmware's USB MAVLink link to ground stations: udpout:HOST:PORT, "
                        "udpin:[HOST:]PORT (any number of GCSs), tcpin:[HOST:]PORT; repeatable; "
                        "HOST defaults to 127.0.0.1")
    p.add_argument("--hover", action="store_true", help="start in hover at 1 m instead of on the ground")
    p.add_argument("--true-state", action="store_true",
                   help="control from the true state instead of the firmware's estimator")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--scenario", default="default",
                   choices=["default", "hover", "step", "arm_sweep", "wind_gust", "pick_and_place"],
                   help="default: the firmware-in-the-loop flight above. The others run the shared_c controller "
                        "and the firmware's mission (host library) in closed loop with the world and write their "
                        "figures (the flight-control acceptance numbers) to DIR/summary.json")
    p.add_argument("--runs", type=int, default=100, help="pick_and_place: Monte Carlo runs (default 100)")
    p.add_argument("--sitl", action="store_true",
                   help="with --scenario: fly it with the whole firmware in the loop (aerohook.sim.sitl_scenarios); "
                        "the default flight always is")
    p.set_defaults(func=run)


def run_scenario(args: argparse.Namespace) -> int:
    import numpy as np

    if getattr(args, "sitl", False):
        from ..sim.sitl_scenarios import SCENARIOS
    else:
        from ..sim.scenarios_flight import SCENARIOS

    fn = SCENARIOS[args.scenario]
    kwargs = {"seed": args.seed}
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
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    scalars = {k: v for k, v in summary.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    print(f"aerohook sim --scenario {args.scenario}: " + ", ".join(f"{k} {v:.4g}" for k, v in scalars.items()))
    print(f"  summary in {args.out / 'summary.json'}")
    return 0


def run(args: argparse.Namespace) -> int:
    if getattr(args, "scenario", "default") != "default":
        return run_scenario(args)
    from ..sim.sitl import LINK_USB, Sitl, SitlConfig
    from ..sim.sitl_flight import FlightPlan, fly
    from ..tlog import FrameSplitter, TlogWriter

    if not args.duration > 0:
        raise SystemExit("aerohook sim: --duration must be > 0 seconds")
    args.out.mkdir(parents=True, exist_ok=True)
    tlog_path = args.out / "flight.tlog"
    tlog_path.unlink(missing_ok=True)  # TlogWriter appends
    router = None
    if args.gcs:
        from ..gcs.router import Router

        try:
            router = Router(_endpoints(args.gcs))
        except OSError as e:
            print(f"aerohook sim: --gcs: {e}", file=sys.stderr)
            raise SystemExit(2)

    with TlogWriter(tlog_path) as tlog:
        sitl: Sitl
        frames = FrameSplitter()  # cut, not decoded: the log is read back by pymavlink anyway

        def on_tx(link: int, data: bytes, t_us: int) -> None:
            if link != LINK_USB:
                return
            for frame in frames.feed(data):
                tlog.write(frame, t_us)
            if router is not None:
                router.send(data)

        def from_gcs(s: Sitl) -> None:
            for frame in router.poll():
                s.lib.ah_app_link_feed(LINK_USB, frame, len(frame))

        cfg = SitlConfig(seed=args.seed, start_on_ground=not args.hover,
                         state_source="truth" if args.true_state else "estimator")
        sitl = Sitl(cfg, on_tx=on_tx)
        if not sitl.setup_ok:
            raise SystemExit("aerohook sim: the flight application refused its configuration")
        summary = fly(sitl, args.duration, FlightPlan(), progress=not args.no_progress, realtime=args.realtime,
                      each_step=from_gcs if router is not None else None)
        summary["tlog_records"] = tlog.records
    if router is not None:
        router.close()
    summary["tlog"] = str(tlog_path)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    fmt = lambda v, unit, scale=1.0: "n/a" if v is None else f"{v * scale:.3g} {unit}"
    print(f"aerohook sim: {args.duration:g} s simulated in {summary['wall_s']:.2f} s wall "
          f"({summary['realtime_factor']:.2f}x realtime), state from the {cfg.state_source}")
    print(f"  hover position error rms {fmt(summary['position_rms_m'], 'mm', 1e3)}, "
          f"max {fmt(summary['position_max_m'], 'mm', 1e3)}; attitude rms {fmt(summary['attitude_rms_deg'], 'deg')}; "
          f"failovers {summary['sensor_failovers']}, estimator rejections {summary['estimator_rejections']}")
    print(f"  {summary['tlog_records']} telemetry frames in {tlog_path}; summary in {args.out / 'summary.json'}")
    return 0
