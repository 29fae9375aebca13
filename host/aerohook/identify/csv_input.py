"""Measurement tables from CSV files: named columns, units converted to SI.

A quantity may be given in one of several units (``thrust_N``, ``thrust_g`` or
``thrust_kgf``); exactly one of them must be present. Rows holding an empty cell,
``nan`` or an infinity in a needed column are skipped and counted; any other
unreadable cell is an error naming its line. Every error is an ``InputError`` whose
message lists the expected column names and their units.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from . import InputError

__all__ = ["Column", "Table", "read_csv", "G0"]

G0 = 9.80665  # standard gravity [m/s^2]: a scale's gram or kilogram-force reading -> newtons


@dataclass(frozen=True)
class Column:
    """One quantity: its name in the table and the headers (with factor to SI, unit) it may come as."""
    name: str
    choices: tuple[tuple[str, float, str], ...]
    required: bool = True

    def describe(self) -> str:
        alts = " or ".join(f"{h} [{u}]" for h, _, u in self.choices)
        return alts if self.required else f"optional {alts}"


@dataclass
class Table:
    columns: dict[str, "object"]          # quantity name -> numpy float64 array (SI)
    source: dict[str, str] = field(default_factory=dict)  # quantity name -> header it came from
    rows: int = 0                        # rows used
    skipped_nan: int = 0                 # rows skipped for NaN / empty cells

    def __getitem__(self, key: str):
        return self.columns[key]

    def __contains__(self, key: str) -> bool:
        return key in self.columns


def _expected(cols: Sequence[Column]) -> str:
    return "; ".join(c.describe() for c in cols)


def read_csv(path: str | Path, cols: Sequence[Column], min_rows: int = 2, what: str = "data") -> Table:
    """Reads ``path`` into a Table of the quantities ``cols`` (SI units)."""
    import numpy as np

    p = Path(path)
    expected = _expected(cols)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"{p}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read it as a text CSV ({exc.__class__.__name__}); "
                         f"expected columns: {expected}") from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError(f"{p}: empty file; expected a header row with columns: {expected}")
    reader = csv.reader(lines, skipinitialspace=True)
    header = [h.strip() for h in next(reader)]
    index = {h: k for k, h in enumerate(header)}
    picked: list[tuple[Column, str, float, int]] = []
    for c in cols:
        present = [(h, f) for h, f, _ in c.choices if h in index]
        if len(present) > 1:
            raise InputError(f"{p}: mixed units, both {' and '.join(h for h, _ in present)} are present; "
                             f"give {c.name} in one unit only ({c.describe()})")
        if not present:
            if c.required:
                raise InputError(f"{p}: no {c.name} column (header: {', '.join(header)}); "
                                 f"expected columns: {expected}")
            continue
        h, f = present[0]
        picked.append((c, h, f, index[h]))
    values: list[list[float]] = [[] for _ in picked]
    skipped = 0
    for lineno, row in enumerate(reader, start=2):
        cells = []
        bad = False
        for c, h, f, k in picked:
            cell = row[k].strip() if k < len(row) else ""
            try:
                v = float(cell) if cell else math.nan
            except ValueError:
                raise InputError(f"{p}: line {lineno}: column {h} holds {cell[:20]!r}, not a number") from None
            if not math.isfinite(v):
                bad = True
            cells.append(v * f)
        if bad:
            skipped += 1
            continue
        for dst, v in zip(values, cells):
            dst.append(v)
    n = len(values[0]) if values else 0
    if n < min_rows:
        raise InputError(f"{p}: too few points, {n} usable rows ({skipped} skipped for NaN / empty cells); "
                         f"{what} needs at least {min_rows}")
    return Table(columns={c.name: np.asarray(v, dtype=float) for (c, _, _, _), v in zip(picked, values)},
                 source={c.name: h for c, h, _, _ in picked}, rows=n, skipped_nan=skipped)
