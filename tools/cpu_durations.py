#!/usr/bin/env python3
"""Sum the CPU seconds pytest wrote under AH_CPU_LOG=DIR (tests/conftest.py), per test
file (or per test with --tests), slowest first.

    AH_CPU_LOG=build/cpu .venv/bin/python -m pytest -n 2 tests/...
    python3 tools/cpu_durations.py build/cpu [--tests] [--top N] [--write tests/cpu_durations.json]

--write merges the per-test figures into the table tests/conftest.py orders the
pytest-xdist queue by (longest first); tests it does not list count as short.
"""
from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=Path)
    ap.add_argument("--tests", action="store_true", help="one line per test, not per file")
    ap.add_argument("--top", type=int, default=40)
    ap.add_argument("--write", type=Path, metavar="JSON", help="merge the per-test CPU seconds into this table")
    args = ap.parse_args(argv)
    logs = sorted(args.dir.glob("cpu-*.jsonl"))
    if not logs:
        print(f"cpu_durations: no cpu-*.jsonl in {args.dir}", file=sys.stderr)
        return 2
    if args.write:
        table = json.loads(args.write.read_text()) if args.write.exists() else {}
        for log in logs:
            for line in log.read_text().splitlines():
                rec = json.loads(line)
                table[rec["test"]] = round(rec["own"] + rec["children"], 2)
        args.write.write_text(json.dumps(dict(sorted(table.items())), indent=0) + "\n")
    rows: dict[str, list[float]] = defaultdict(lambda: [0.0, 0.0, 0.0, 0])
    for log in logs:
        for line in log.read_text().splitlines():
            rec = json.loads(line)
            key = rec["test"] if args.tests else rec["test"].split("::")[0]
            row = rows[key]
            row[0] += rec["own"]
            row[1] += rec["children"]
            row[2] += rec["wall"]
            row[3] += 1
    total = sum(r[0] + r[1] for r in rows.values())
    print(f"{'cpu s':>8} {'own':>8} {'child':>8} {'wall s':>8} {'n':>4}  {'test' if args.tests else 'file'}")
    for key, (own, kids, wall, n) in sorted(rows.items(), key=lambda kv: -(kv[1][0] + kv[1][1]))[:args.top]:
        print(f"{own + kids:8.1f} {own:8.1f} {kids:8.1f} {wall:8.1f} {n:4d}  {key}")
    print(f"{total:8.1f} total CPU s over {sum(int(r[3]) for r in rows.values())} tests in {len(rows)} "
          f"{'tests' if args.tests else 'files'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
