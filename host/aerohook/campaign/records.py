"""A campaign's files: DIR/campaign.json (what to run), DIR/runs.csv (one row per
finished run, appended and flushed as runs finish, sorted by run at the end) and
DIR/summary.json (counts, success rate with its 95 % Wilson interval, wall time).

runs.csv holds ``run, seed, success, reason, place_error_m, mission_s``, one column
per drawn randomization, and machine timings only in columns ending ``_wall_s``.
Floats are written with ``repr`` (shortest round-trip form), so two campaigns with
the same draws and outcomes give byte-identical files apart from the ``_wall_s``
columns. A row cut short by a killed campaign is dropped on reading (its run is
then redone by ``--resume``).
"""
from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any, Iterable

from .runner import FIXED_COLUMNS, WALL_COLUMN

__all__ = ["wilson", "columns", "RunsWriter", "read_runs", "summarize", "format_value", "SPEC_FILE", "RUNS_FILE",
           "SUMMARY_FILE"]

SPEC_FILE, RUNS_FILE, SUMMARY_FILE = "campaign.json", "runs.csv", "summary.json"
Z95 = 1.959963984540054  # the standard normal's 97.5 % quantile


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (Wilson 1927): the centre
    (k + z^2/2) / (n + z^2), half width z sqrt(k (n - k) / n + z^2 / 4) / (n + z^2)."""
    if n <= 0:
        return 0.0, 1.0
    centre = (successes + z * z / 2.0) / (n + z * z)
    half = z * math.sqrt(successes * (n - successes) / n + z * z / 4.0) / (n + z * z)
    return max(0.0, centre - half), min(1.0, centre + half)


def columns(draw_names: Iterable[str]) -> list[str]:
    return [*FIXED_COLUMNS, *draw_names, WALL_COLUMN]


def format_value(v: Any) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    return str(v)


class RunsWriter:
    """Appends rows to DIR/runs.csv, one flushed line per finished run."""

    def __init__(self, path: Path, cols: list[str]):
        self.path, self.cols = path, cols
        fresh = not path.exists() or path.stat().st_size == 0
        self._fh = path.open("a", newline="", encoding="utf-8")
        self._w = csv.writer(self._fh, lineterminator="\n")
        if fresh:
            self._w.writerow(cols)
            self._fh.flush()

    def write(self, row: dict[str, Any]) -> None:
        self._w.writerow([format_value(row[c]) for c in self.cols])
        self._fh.flush()

    def close(self) -> None:
        self._fh.close()


def _parse(col: str, text: str) -> Any:
    if col in ("run", "seed"):
        return int(text)
    if col == "success":
        if text not in ("0", "1"):
            raise ValueError(f"success must be 0 or 1, got {text!r}")
        return text == "1"
    if col == "reason":
        return text
    return float(text)


def read_runs(path: Path) -> tuple[list[str], dict[int, dict[str, Any]]]:
    """(columns, {run: row}) of a runs.csv; rows that do not parse (a line cut short) are dropped."""
    if not path.exists():
        return [], {}
    text = path.read_text(encoding="utf-8")
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        return [], {}
    if list(header[:len(FIXED_COLUMNS)]) != list(FIXED_COLUMNS) or header[-1] != WALL_COLUMN:
        raise ValueError(f"{path}: not a campaign runs.csv (header {header[:3]}...)")
    ends_clean = text.endswith("\n")
    lines = list(reader)
    rows: dict[int, dict[str, Any]] = {}
    for k, fields in enumerate(lines):
        if len(fields) != len(header) or (k == len(lines) - 1 and not ends_clean):
            continue
        try:
            row = {c: _parse(c, f) for c, f in zip(header, fields)}
        except ValueError:
            continue
        rows[row["run"]] = row
    return header, rows


def rewrite_sorted(path: Path, cols: list[str], rows: dict[int, dict[str, Any]]) -> None:
    tmp = path.with_suffix(".csv.tmp")
    with tmp.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(cols)
        for run in sorted(rows):
            w.writerow([format_value(rows[run][c]) for c in cols])
    tmp.replace(path)


def summarize(spec_json: dict[str, Any], rows: dict[int, dict[str, Any]], wall_s: float, engine: str,
              workers: int | None, runs_now: int) -> dict[str, Any]:
    """summary.json; ``wall_s`` and ``runs_now`` are this session's (a resumed campaign's
    earlier runs are in ``run_wall_s_total``)."""
    n = len(rows)
    ok = sum(bool(r["success"]) for r in rows.values())
    lo, hi = wilson(ok, n)
    placed = [r["place_error_m"] for r in rows.values() if not math.isnan(r["place_error_m"])]
    failed = [rows[k] for k in sorted(rows) if not rows[k]["success"]]
    # a run the engine gave up on (worker lost) has no wall time: NaN, which JSON cannot hold
    run_wall = sum(r[WALL_COLUMN] for r in rows.values() if not math.isnan(r[WALL_COLUMN]))
    crashes = sum(r["reason"].startswith("crash") for r in failed)
    return {
        "scenario": spec_json["scenario"], "sitl": spec_json["sitl"], "seed": spec_json["seed"],
        "vary": spec_json["vary"], "perturbations": spec_json.get("perturb") or {}, "runs": n, "successes": ok, "success_rate": ok / n if n else None,
        "success_rate_wilson_95": [lo, hi],
        "crashes": crashes,
        "errors": sum(r["reason"].startswith("error:") for r in failed),
        "place_error_max_m": max(placed) if placed else None,
        "place_error_mean_m": sum(placed) / len(placed) if placed else None,
        "failures": [{"run": r["run"], "seed": r["seed"], "reason": r["reason"]} for r in failed],
        "failure_reasons": _reason_counts(failed),
        "wall_s": wall_s, "run_wall_s_total": run_wall, "engine": engine, "workers": workers,
        "runs_this_session": runs_now, "runs_per_s": runs_now / wall_s if wall_s > 0 and runs_now else None,
        # the acceptance: at least 95 % success and not a single crash (a crash can cost
        # the vehicle; no success rate makes up for it)
        "pass": bool(n and ok >= math.ceil(0.95 * n) and crashes == 0),
    }


def _reason_counts(failed: list[dict[str, Any]]) -> dict[str, int]:
    """How many failed runs gave each reason, its figures in brackets left out (so the
    same cause with another tilt or time counts once)."""
    out: dict[str, int] = {}
    for r in failed:
        key = r["reason"].split(" (", 1)[0] or "unknown"
        out[key] = out.get(key, 0) + 1
    return dict(sorted(out.items(), key=lambda kv: (-kv[1], kv[0])))


def write_json(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, indent=2, allow_nan=False, default=str))
    tmp.replace(path)
