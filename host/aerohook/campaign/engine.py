"""Where a campaign's runs execute: in this process (one worker), on a local process
pool (``concurrent.futures``, forkserver start so workers fork from a clean process
that has done a worker's one-time start-up, see ``worker.py``), or on a Dask distributed cluster (``--scheduler
tcp://HOST:PORT``; ``pip install aerohook[cluster]``). Every engine calls the same
``runner.run_one(spec, run)``, so the rows do not depend on the engine.

A worker process that dies (segfault, OOM kill) takes its runs with it: the local
pool is rebuilt and those runs are submitted again, up to ``MAX_ATTEMPTS`` times,
then recorded as failed; Dask's scheduler reschedules a lost worker's tasks itself
(its ``allowed-failures``) and a task it gives up on (KilledWorker) is recorded the
same way.
"""
from __future__ import annotations

import os
import time
from collections import defaultdict
from dataclasses import asdict
from pathlib import Path
from typing import Any, Callable, Iterator

from . import records
from .runner import failed_row, run_one
from .worker import warm_up
from .spec import CampaignSpec, SpecError, draw

__all__ = ["EngineError", "run_campaign", "default_workers", "MAX_ATTEMPTS"]

MAX_ATTEMPTS = 3
SCHEDULER_TIMEOUT_S = 5.0


class EngineError(RuntimeError):
    """The engine cannot start (unreachable scheduler, missing dask): a one-line user error."""


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _inline(spec: dict[str, Any], todo: list[int], workers: int) -> Iterator[dict[str, Any]]:
    for i in todo:
        yield run_one(spec, i)


def _pool(spec: dict[str, Any], todo: list[int], workers: int) -> Iterator[dict[str, Any]]:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(["aerohook.campaign.worker_preload"])
    attempts: dict[int, int] = defaultdict(int)
    pending = list(todo)
    while pending:
        # the initializer is a no-op in a worker forked warm; it covers a forkserver this
        # process had already started without the preload
        pool = ProcessPoolExecutor(max_workers=min(workers, len(pending)), mp_context=ctx, initializer=warm_up)
        lost: list[int] = []
        try:
            futs = {pool.submit(run_one, spec, i): i for i in pending}
            for fut in as_completed(futs):
                try:
                    row = fut.result()
                except BrokenProcessPool:
                    lost.append(futs[fut])
                    continue
                yield row
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        pending = []
        for i in sorted(lost):
            attempts[i] += 1
            if attempts[i] >= MAX_ATTEMPTS:
                yield failed_row(spec, i, f"worker lost ({attempts[i]} attempts)")
            else:
                pending.append(i)


def _dask(address: str) -> Callable[[dict[str, Any], list[int], int], Iterator[dict[str, Any]]]:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise EngineError("--scheduler needs Dask distributed: pip install 'aerohook[cluster]'") from None
    try:
        client = Client(address, timeout=SCHEDULER_TIMEOUT_S, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise EngineError(f"cannot reach the Dask scheduler at {address}: {msg}") from None

    def run(spec: dict[str, Any], todo: list[int], workers: int) -> Iterator[dict[str, Any]]:
        token = f"{spec['scenario']}-{spec['seed']}-{time.time_ns()}"
        futs = []
        try:
            _register_warm_up(client)
            futs = [client.submit(run_one, spec, i, pure=False, key=f"aerohook-run-{token}-{i}") for i in todo]
            index = {f.key: i for f, i in zip(futs, todo)}
            for fut in as_completed(futs, loop=client.loop):
                try:
                    row = fut.result()
                except Exception as exc:  # noqa: BLE001 - KilledWorker and the like: the run failed
                    row = failed_row(spec, index[fut.key], f"worker lost: {type(exc).__name__}")
                yield row
        finally:
            client.cancel(futs)
            client.close()

    return run


def _register_warm_up(client: Any) -> None:
    """Warm every worker of the cluster once (and each that joins later), not in its first run."""
    from .dask_plugin import WarmUpPlugin

    try:
        client.register_plugin(WarmUpPlugin(), name=WarmUpPlugin.name)
    except Exception:  # noqa: BLE001 - a worker that cannot unpickle the plugin warms in its first run
        pass


def _prepare(spec: CampaignSpec | None, out: Path, resume: bool) -> tuple[CampaignSpec, list[str], dict]:
    spec_path, runs_path = out / records.SPEC_FILE, out / records.RUNS_FILE
    if resume:
        if not spec_path.exists():
            raise SpecError(f"--resume {out}: no {records.SPEC_FILE} there (not a campaign folder)")
        try:
            spec = CampaignSpec.from_json(spec_path.read_text())
        except (ValueError, TypeError) as exc:
            raise SpecError(f"--resume {out}: {records.SPEC_FILE} unreadable ({exc})") from None
        cols = records.columns(draw(spec, 0))
        try:
            header, done = records.read_runs(runs_path)
        except ValueError as exc:
            raise SpecError(f"--resume: {exc}") from None
        if header and header != cols:
            raise SpecError(f"--resume {out}: runs.csv columns do not match {records.SPEC_FILE}")
        if done:  # drop cut-short lines for good: rewrite what parsed, then append
            records.rewrite_sorted(runs_path, cols, done)
        elif runs_path.exists():
            runs_path.unlink()
        return spec, cols, done
    assert spec is not None
    spec.validate()
    if runs_path.exists() and runs_path.stat().st_size > 0:
        raise SpecError(f"{out} already holds a campaign (runs.csv): --resume {out} finishes it, "
                        "or choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    spec_path.write_text(spec.to_json())
    return spec, records.columns(draw(spec, 0)), {}


def run_campaign(spec: CampaignSpec | None, out: Path, *, workers: int | None = None, scheduler: str | None = None,
                 resume: bool = False, progress: bool = True,
                 on_row: Callable[[dict[str, Any]], None] | None = None, plot: bool = True) -> dict[str, Any]:
    """Run (or with ``resume``, finish) a campaign into folder ``out``; the summary.

    ``spec`` is ignored when resuming (DIR/campaign.json is the campaign). ``on_row``
    is called after each row is on disk (an exception there cuts the campaign; what is
    written stays for ``resume``)."""
    out = Path(out)
    workers = default_workers() if workers is None else workers
    if workers < 1:
        raise SpecError(f"--workers must be >= 1, got {workers}")
    spec, cols, done = _prepare(spec, out, resume)
    spec_d = asdict(spec)
    todo = [i for i in range(spec.runs) if i not in done]
    if scheduler:
        engine, name = _dask(scheduler), f"dask {scheduler}"
    elif workers == 1:
        engine, name = _inline, "inline"
    else:
        engine, name = _pool, f"local pool of {workers}"
    rows = dict(done)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=spec.runs, initial=len(done), unit="run", desc=f"{spec.scenario} ({name})", leave=True)
    ok = sum(r["success"] for r in rows.values())
    writer = records.RunsWriter(out / records.RUNS_FILE, cols)
    t0 = time.perf_counter()
    try:
        for row in engine(spec_d, todo, workers):
            writer.write(row)
            rows[row["run"]] = row
            ok += bool(row["success"])
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(f"{ok} ok of {len(rows)}")
            if on_row is not None:
                on_row(row)
    finally:
        writer.close()
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    records.rewrite_sorted(out / records.RUNS_FILE, cols, rows)
    summary = records.summarize(spec_d, rows, wall, name, None if scheduler else workers, len(todo))
    records.write_json(out / records.SUMMARY_FILE, summary)
    if plot:
        from .plot import plot_campaign
        summary["plots"] = plot_campaign(out, spec, rows)
        records.write_json(out / records.SUMMARY_FILE, summary)
    return summary
