"""``aerohook sim --scenario S --runs N`` as a campaign: the options it adds to the
sim command and the command body (argparse namespace in, exit status out)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["add_arguments", "wants_campaign", "run"]

CAMPAIGN_OPTS = ("workers", "scheduler", "resume", "vary", "wind", "gyro_bias_step", "camera_latency", "camera_hz",
                 "camera_flips", "pallet_offset")
PERTURB_OPTS = CAMPAIGN_OPTS[4:]


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("campaigns (--scenario pick_and_place or hover with --runs N)")
    g.add_argument("--workers", type=int, metavar="K", help="local worker processes (default: all cores)")
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask distributed scheduler")
    g.add_argument("--resume", type=Path, metavar="DIR", help="finish the campaign in DIR without redoing its runs")
    g.add_argument("--vary", action="append", metavar="NAME=LO:HI",
                   help="draw NAME uniformly in [LO, HI] per run and record it (payload_mass, wind, sensor_noise, "
                        "pallet_offset, or a vehicle parameter path such as rotors.k_t); repeatable")
    q = p.add_argument_group("perturbations (--scenario pick_and_place --sitl; aerohook.sim.perturb)")
    q.add_argument("--wind", metavar="MEAN,TURB,GUST",
                   help="mean wind (heading drawn per run), turbulence std per horizontal axis and a 1-cosine "
                        "gust peak along it (start drawn per run), all m/s")
    q.add_argument("--gyro-bias-step", metavar="RAD_S@T",
                   help="the gyro bias steps by RAD_S rad/s (axis drawn per run) at T simulated seconds")
    q.add_argument("--camera-latency", type=float, metavar="S",
                   help="camera frames arrive S seconds after exposure, stamped with the exposure time")
    q.add_argument("--camera-hz", type=float, metavar="HZ", help="camera frame rate (default 30)")
    q.add_argument("--camera-flips", type=float, metavar="P", help="probability of a flipped marker pose per frame")
    q.add_argument("--pallet-offset", type=float, metavar="M",
                   help="the pallet lies M metres from where the mission is told (direction drawn per run); the "
                        "companion's pallet camera reports it as LANDING_TARGET")


def wants_campaign(args: argparse.Namespace) -> bool:
    """A Monte Carlo scenario, an explicit --runs, or any campaign option."""
    if getattr(args, "resume", None) is not None:
        return True
    if any(getattr(args, k, None) for k in CAMPAIGN_OPTS):
        return True
    return getattr(args, "scenario", "default") == "pick_and_place" or getattr(args, "runs", None) is not None


def perturbations(args: argparse.Namespace) -> dict:
    """The perturbation flags as ``Perturbations.to_dict()`` (empty: none); PerturbError for bad values."""
    from ..sim.perturb import Perturbations, parse_bias_step, parse_wind

    p = Perturbations(
        wind=None if args.wind is None else parse_wind(args.wind),
        gyro_bias_step=None if args.gyro_bias_step is None else parse_bias_step(args.gyro_bias_step),
        camera_latency=args.camera_latency, camera_hz=args.camera_hz, camera_flips=args.camera_flips,
        pallet_offset=args.pallet_offset)
    return p.validate().to_dict()


def _fail(msg: str) -> int:
    print(f"aerohook sim: {msg}", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    from ..sim.perturb import PerturbError
    from .engine import EngineError, run_campaign
    from .spec import CampaignSpec, SpecError, parse_vary

    if getattr(args, "vehicle", None) is not None:
        # the campaign draws its vehicles around the default one (--vary NAME=LO:HI sweeps a parameter)
        raise SystemExit(f"aerohook sim: --vehicle is not taken by a campaign ({args.scenario}): "
                         "vary the vehicle with --vary NAME=LO:HI instead")
    try:
        perturb = perturbations(args)
        if args.resume is not None:
            if perturb:
                raise SpecError("--resume takes the campaign's perturbations from its campaign.json; give none")
            spec, out = None, args.resume
        else:
            runs = 100 if args.runs is None else args.runs
            spec = CampaignSpec(scenario=args.scenario, runs=runs, seed=args.seed, vary=parse_vary(args.vary),
                                sitl=bool(getattr(args, "sitl", False)), perturb=perturb).validate()
            out = args.out
        if args.scheduler and not args.scheduler.startswith(("tcp://", "tls://", "ucx://", "inproc://")):
            raise SpecError(f"--scheduler expects tcp://HOST:PORT, got {args.scheduler!r}")
        summary = run_campaign(spec, out, workers=args.workers, scheduler=args.scheduler,
                               resume=args.resume is not None, progress=not args.no_progress)
    except (SpecError, EngineError, PerturbError) as exc:
        return _fail(str(exc))
    except KeyboardInterrupt:
        print(f"aerohook sim: cut; the finished runs are in {out}/runs.csv (aerohook sim --resume {out} "
              "finishes the campaign)", file=sys.stderr)
        return 130
    lo, hi = summary["success_rate_wilson_95"]
    print(f"aerohook sim --scenario {summary['scenario']}: {summary['successes']} of {summary['runs']} runs "
          f"succeeded ({summary['success_rate'] * 100:.1f} %, 95 % Wilson {lo * 100:.1f}-{hi * 100:.1f} %); "
          f"{summary['runs_this_session']} runs in {summary['wall_s']:.1f} s on {summary['engine']}")
    print(f"  runs in {Path(out) / 'runs.csv'}, summary in {Path(out) / 'summary.json'}")
    return 0
