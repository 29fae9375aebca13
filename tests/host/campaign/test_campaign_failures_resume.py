"""A run that raises is a recorded failure, not the campaign's end; a campaign cut
after two runs is finished by --resume without redoing those two."""
from __future__ import annotations

import csv
from pathlib import Path

import pytest

from aerohook.campaign.engine import run_campaign
from aerohook.campaign.records import format_value, read_runs
from aerohook.campaign.spec import CampaignSpec


def rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_a_run_that_raises_is_recorded_and_the_campaign_completes(tmp_path):
    # a base mass drawn <= 0 makes the plant's vehicle invalid: Params refuses it (ValueError) inside the run
    spec = CampaignSpec(scenario="hover", runs=6, seed=3, vary={"bodies.0.mass": (-1.5, 2.5)})
    s = run_campaign(spec, tmp_path, workers=2, progress=False, plot=False)
    table = rows(tmp_path / "runs.csv")
    assert len(table) == 6 and s["runs"] == 6
    bad = [r for r in table if float(r["bodies.0.mass"]) <= 0.0]
    good = [r for r in table if float(r["bodies.0.mass"]) > 0.0]
    assert bad and good, "the draw range must give both kinds"
    for r in bad:
        # ParamsError is the parameter checks' ValueError
        assert r["success"] == "0" and r["reason"].startswith(("error: ValueError", "error: ParamsError"))
        assert "mass" in r["reason"]
    for r in good:
        assert not r["reason"].startswith("error:")
    assert s["errors"] == len(bad)


class Cut(Exception):
    pass


def test_resume_finishes_a_cut_campaign_without_redoing_its_runs(tmp_path):
    spec = CampaignSpec(scenario="hover", runs=4, seed=5, vary={"sensor_noise": (0.5, 2.0)})
    seen = []

    def cut_after_two(row):
        seen.append(row["run"])
        if len(seen) == 2:
            raise Cut

    with pytest.raises(Cut):
        run_campaign(spec, tmp_path / "cut", workers=1, progress=False, plot=False, on_row=cut_after_two)
    _, first = read_runs(tmp_path / "cut" / "runs.csv")
    assert sorted(first) == [0, 1] and not (tmp_path / "cut" / "summary.json").exists()
    # a line cut short by the kill is dropped (and its run redone), not read as a run
    with (tmp_path / "cut" / "runs.csv").open("a") as fh:
        fh.write("2,12345,1,,na")
    redone = []
    s = run_campaign(None, tmp_path / "cut", resume=True, workers=2, progress=False, plot=False,
                     on_row=lambda r: redone.append(r["run"]))
    assert sorted(redone) == [2, 3] and s["runs"] == 4 and s["runs_this_session"] == 2
    _, final = read_runs(tmp_path / "cut" / "runs.csv")
    assert sorted(final) == [0, 1, 2, 3]
    text = lambda row: {k: format_value(v) for k, v in row.items()}   # as written (NaN == NaN there)
    for i in (0, 1):  # the rows of the first session are untouched, timings included
        assert text(final[i]) == text(first[i])
    whole = run_campaign(CampaignSpec(**{**spec.__dict__}), tmp_path / "whole", workers=1, progress=False,
                         plot=False)
    _, ref = read_runs(tmp_path / "whole" / "runs.csv")
    strip = lambda t: {k: {c: v for c, v in text(r).items() if not c.endswith("_wall_s")} for k, r in t.items()}
    assert strip(final) == strip(ref) and whole["successes"] == s["successes"]


def test_a_run_lost_with_its_worker_still_gives_a_summary(tmp_path):
    # the row of a run whose worker died on every attempt has no wall time (NaN); the
    # summary must still be written, with the other runs' wall time only
    from aerohook.campaign.records import summarize, write_json
    from aerohook.campaign.runner import failed_row

    spec = CampaignSpec(scenario="hover", runs=2, seed=5)
    lost = failed_row(spec, 0, "worker lost (3 attempts)")
    done = failed_row(spec, 1, "placeholder")
    done.update(success=True, reason="", run_wall_s=2.5)
    s = summarize({"scenario": "hover", "sitl": False, "seed": 5, "vary": {}}, {0: lost, 1: done}, 3.0,
                  "local pool of 2", 2, 2)
    write_json(tmp_path / "summary.json", s)
    assert s["run_wall_s_total"] == 2.5 and s["successes"] == 1
    assert s["failure_reasons"] == {"worker lost": 1}
