"""``aerohook scenario NAME [--plot PNG] [--csv FILE]``: the thesis's chapter-6 dynamics experiments."""
from __future__ import annotations

import argparse
import json


# the keys of aerohook.sim.scenarios.SCENARIOS, named here so that parsing the command
# line does not import the simulator (a test keeps the two equal)
SCENARIO_NAMES = ("6.1", "6.2", "6.3", "6.4")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scenario", help="run a thesis dynamics scenario (6.1-6.4) on the simulated plant",
                       description="The thesis's chapter-6 dynamics experiments on the plant model: 6.1 and 6.3 "
                                   "release the arm from theta2 = -pi/2 / +pi/2, 6.2 drives joint 1, 6.4 joint 2 "
                                   "(the run prints each scenario's full title).",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("name", choices=SCENARIO_NAMES, help="scenario number")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's own)")
    p.add_argument("--dt", type=float, default=1e-3, help="integrator step [s] (default 0.001)")
    p.add_argument("--integrator", choices=["rk4", "semi_implicit"], default="rk4")
    p.add_argument("--rigid", action="store_true",
                   help="rigid-body model only, as the thesis simulated it (no rotor lag, drag, joint friction or "
                        "limits); 6.2 then spins joint 1 up without bound")
    p.add_argument("--vehicle", metavar="FILE",
                   help="a vehicle overlay TOML (aerohook identify/calibrate --write-vehicle) to simulate instead of "
                        "the default vehicle")
    p.add_argument("--plot", metavar="PNG", help="write a plot of states and derivatives")
    p.add_argument("--csv", metavar="FILE", help="write the logged time histories")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..sim import scenarios
    from ..sim.plant import PlantConfig

    if args.dt is not None and not args.dt > 0:
        raise SystemExit("--dt must be > 0")
    if args.duration is not None and not args.duration > 0:
        raise SystemExit("--duration must be > 0")
    log_every = max(1, int(round(0.005 / args.dt)))
    prm = None
    if args.vehicle:
        from ..params import load_vehicle

        try:
            prm = load_vehicle(args.vehicle)
        except (OSError, ValueError) as exc:
            raise SystemExit(f"aerohook scenario: --vehicle: {exc}") from None
    res = scenarios.run(args.name, duration=args.duration, dt=args.dt, log_every=log_every, params=prm,
                        config=(PlantConfig.rigid if args.rigid else PlantConfig)(integrator=args.integrator))
    if args.plot or args.csv:
        from ..sim.scenario_plot import plot, write_csv

        if args.csv:
            write_csv(res, args.csv)
        if args.plot:
            plot(res, args.plot)
    print(json.dumps({"scenario": res.name, "title": res.title, "outcome": res.outcome}, indent=2))
    return 0
