"""The same campaign gives the same runs.csv whatever executes it: in-process (one
worker), a local pool of two processes and a Dask LocalCluster of two worker
processes (the --scheduler code path). Only the machine-timing columns (``*_wall_s``)
may differ."""
from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from aerohook.campaign.engine import run_campaign
from aerohook.campaign.records import wilson
from aerohook.campaign.spec import CampaignSpec

SPEC = dict(scenario="hover", runs=4, seed=11, vary={"wind": (0.0, 4.0), "rotors.k_t": (1.0e-5, 1.15e-5)})


def table(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [{k: v for k, v in r.items() if not k.endswith("_wall_s")} for r in rows]


def test_one_worker_two_workers_and_a_dask_cluster_write_the_same_runs(tmp_path):
    distributed = pytest.importorskip("distributed")
    a = run_campaign(CampaignSpec(**SPEC), tmp_path / "one", workers=1, progress=False, plot=False)
    b = run_campaign(CampaignSpec(**SPEC), tmp_path / "two", workers=2, progress=False, plot=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  scheduler_port=0) as cluster:
        c = run_campaign(CampaignSpec(**SPEC), tmp_path / "dask", scheduler=cluster.scheduler_address,
                         progress=False)
    one, two, dask = (table(tmp_path / d / "runs.csv") for d in ("one", "two", "dask"))
    assert len(one) == 4 and [r["run"] for r in one] == ["0", "1", "2", "3"]
    assert one == two == dask
    # every varied quantity is recorded per run, inside its range; seeds differ per run
    for r in one:
        assert 0.0 <= float(r["wind"]) <= 4.0 and 1.0e-5 <= float(r["rotors.k_t"]) <= 1.15e-5
        assert 0.0 <= float(r["wind_heading_rad"]) < 2 * math.pi
    assert len({r["seed"] for r in one}) == 4
    # the summaries count what the file says
    ok = sum(r["success"] == "1" for r in one)
    for s in (a, b, c):
        assert s["runs"] == 4 and s["successes"] == ok
        assert s["success_rate_wilson_95"] == pytest.approx(list(wilson(ok, 4)))
    assert (tmp_path / "dask" / "outcomes.png").stat().st_size > 0
    assert (tmp_path / "dask" / "sweep.png").stat().st_size > 0
    with (tmp_path / "two" / "runs.csv").open() as fh:
        header = next(csv.reader(fh))
    assert header[:6] == ["run", "seed", "success", "reason", "place_error_m", "mission_s"]
    assert [h for h in header if "wall" in h] == ["run_wall_s"]


def test_wilson_interval_matches_scipy():
    stats = pytest.importorskip("scipy.stats")
    for k, n in ((95, 100), (0, 4), (4, 4), (37, 50), (1, 1)):
        ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        assert wilson(k, n) == pytest.approx((ci.low, ci.high), abs=1e-12)
