"""``aerohook bench campaign``: runs per second of one campaign on each engine, in one
process, one after the other: in-process (1 worker), a local pool of 2 and a Dask
LocalCluster of 2 worker processes. The campaign and its seeds are the same on
each, so the runs (and their runs.csv apart from ``*_wall_s``) are the same; the
figure includes each engine's start-up, as a user pays it. The in-process engine also
gives the CPU seconds per run (this process's CPU time: the runs only), the figure
that does not depend on what else the machine runs. A run that raises would be timed
as a failure that costs nothing (a missing firmware library fails every run in
microseconds), so the bench stops at the first engine with such a run and reports
its reason instead of figures. ``--perturb`` flies a perturbed
firmware-in-the-loop campaign (``half``: every perturbation of ``aerohook bench
robust`` at half strength)."""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

__all__ = ["run", "main", "BenchRunError"]


class BenchRunError(RuntimeError):
    """A run raised: the engine's figures would time the error, not the flight."""


def run(scenario: str = "hover", runs: int = 8, seed: int = 0, sitl: bool = False,
        perturb: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    from .engine import run_campaign
    from .spec import CampaignSpec

    out: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory(prefix="aerohook-bench-campaign-") as tmp:
        def one(name: str, **kw: Any) -> None:
            t0, c0 = time.perf_counter(), time.process_time()
            s = run_campaign(CampaignSpec(scenario, runs=runs, seed=seed, sitl=sitl, perturb=perturb or {}),
                             Path(tmp) / name, progress=False, plot=False, **kw)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            if s["errors"]:
                first = next(f["reason"] for f in s["failures"] if f["reason"].startswith("error:"))
                raise BenchRunError(f"{s['errors']} of {runs} runs raised on {name}: {first}")
            out.append({"engine": name, "runs": runs, "wall_s": wall, "runs_per_s": runs / wall,
                        "successes": s["successes"], "run_wall_s_mean": s["run_wall_s_total"] / runs,
                        "cpu_s_per_run": cpu / runs if kw.get("workers") == 1 else None})

        one("1 worker (in-process)", workers=1)
        one("local pool, 2 workers", workers=2)
        try:
            from distributed import LocalCluster
        except ImportError:
            out.append({"engine": "Dask LocalCluster, 2 workers", "runs": runs, "wall_s": None, "runs_per_s": None,
                        "successes": None, "run_wall_s_mean": None, "note": "pip install 'aerohook[cluster]'"})
        else:
            t0 = time.perf_counter()
            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
                start = time.perf_counter() - t0
                one("Dask LocalCluster, 2 workers", scheduler=c.scheduler_address)
            out[-1]["cluster_start_s"] = start
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m aerohook.campaign.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="hover", choices=["hover", "pick_and_place"])
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--sitl", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--perturb", metavar="JSON|half",
                    help="perturbations (implies pick_and_place --sitl): a JSON object of their fields, e.g. "
                         "'{\"gyro_bias_step\": [0.05, 19.5]}', or half (all of them at half strength)")
    a = ap.parse_args(argv)
    if a.runs < 1:
        ap.error("--runs must be >= 1")
    perturb = None
    if a.perturb is not None:
        import json

        from ..sim.perturb import Perturbations, PerturbError
        from .perturb_bench import HALF, conditions
        try:
            perturb = conditions()[HALF] if a.perturb == "half" else Perturbations.from_dict(json.loads(a.perturb)).to_dict()
        except (ValueError, TypeError, PerturbError) as e:
            ap.error(f"--perturb: {e}".splitlines()[0])
        a.scenario, a.sitl = "pick_and_place", True
    try:
        rows = run(a.scenario, a.runs, seed=a.seed, sitl=a.sitl, perturb=perturb)
    except BenchRunError as e:
        print(f"aerohook bench campaign: {e}".splitlines()[0], file=sys.stderr)
        return 1
    base = rows[0]["runs_per_s"]
    print(f"campaign {a.scenario}{' (firmware in the loop)' if a.sitl else ''}"
          f"{f', perturbed {perturb}' if perturb else ''}, {a.runs} runs per engine, seed {a.seed} "
          "(wall time includes the engine's start-up)")
    print(f"  CPU per run (in-process): {rows[0]['cpu_s_per_run']:.2f} s")
    for r in rows:
        if r["runs_per_s"] is None:
            print(f"  {r['engine']:32s} -  ({r.get('note', '')})")
            continue
        extra = f", cluster start {r['cluster_start_s']:.1f} s (not included)" if "cluster_start_s" in r else ""
        print(f"  {r['engine']:32s} {r['runs_per_s']:6.2f} runs/s  x{r['runs_per_s'] / base:4.2f}  "
              f"({r['wall_s']:.1f} s, {r['run_wall_s_mean']:.2f} s per run, {r['successes']} of {r['runs']} "
              f"succeeded{extra})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
