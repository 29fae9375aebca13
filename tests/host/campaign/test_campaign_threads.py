"""Two firmware-in-the-loop runs on two threads of one process (what a Dask worker
started with several threads does) give the rows the same runs give one after the
other: the firmware host library's boards are selected process-wide, so the runs
must not step each other's board."""
from __future__ import annotations

import threading

from aerohook.campaign.runner import WALL_COLUMN, run_one
from aerohook.campaign.spec import CampaignSpec

SPEC = CampaignSpec(scenario="pick_and_place", sitl=True, runs=2, seed=23, vary={})


def strip(row: dict) -> dict:
    return {k: v for k, v in row.items() if k != WALL_COLUMN}


def test_two_threads_give_the_rows_of_two_sequential_runs():
    alone = [strip(run_one(SPEC, i)) for i in range(2)]
    assert all(r["reason"] == "" or not r["reason"].startswith("error") for r in alone), alone
    got: dict[int, dict] = {}
    start = threading.Barrier(2)

    def fly(i: int) -> None:
        start.wait()
        got[i] = strip(run_one(SPEC, i))

    threads = [threading.Thread(target=fly, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert [got[0], got[1]] == alone
