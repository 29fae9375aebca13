"""Checks of a parameter TOML file before it becomes a ``Params``: every key known
(the default file is the schema: a key it does not have is a typo, answered with a
"did you mean"), every number finite and inside its physical range. The ranges are
wide (a small UAM to a 100 kg one) but exclude values no vehicle has: a 1e300 kg body
would otherwise give an "infinite" hover throttle and invalid JSON.
"""
from __future__ import annotations

import math
from typing import Any

from .cli_errors import UserError, did_you_mean

__all__ = ["ParamsError", "check_keys", "check_values"]


class ParamsError(UserError, ValueError):
    """A parameter file or set that cannot describe a vehicle (one line, says where)."""


# (dotted key, low, high, unit, low inclusive): the physical ranges of the scalars
_RANGES: tuple[tuple[str, float, float, str, bool], ...] = (
    ("gravity", 0.0, 100.0, "m/s^2", False),
    ("bodies[].mass", 0.0, 100.0, "kg", False),
    ("rotors.k_r", 0.0, 1e4, "rad/s per %", False),
    ("rotors.k_t", 0.0, 1.0, "N s^2/rad^2", False),
    ("rotors.k_tau", 0.0, 1.0, "N m s^2/rad^2", False),
    ("rotors.lag", 0.0, 10.0, "s", True),
    ("rotors.battery_nominal", 0.0, 100.0, "V", False),
    ("rotors.esc_pulse_min_us", 0.0, 1e5, "us", False),
    ("rotors.esc_pulse_max_us", 0.0, 1e5, "us", False),
    ("servo.k_m", 0.0, 100.0, "N m/A", False),
    ("servo.viscous", 0.0, 100.0, "N m s/rad", True),
    ("servo.coulomb", 0.0, 100.0, "N m", True),
    ("servo.encoder_counts", 0.0, 1e9, "counts/rev", False),
    ("imu.gyro_noise_density", 0.0, 1.0, "rad/s/sqrt(Hz)", True),
    ("imu.accel_noise_density", 0.0, 10.0, "m/s^2/sqrt(Hz)", True),
    ("imu.gyro_bias_walk", 0.0, 1.0, "rad/s^2/sqrt(Hz)", True),
    ("imu.accel_bias_walk", 0.0, 10.0, "m/s^3/sqrt(Hz)", True),
)


def _where(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _table_keys(default: Any) -> dict[str, Any] | None:
    """The schema of a table or an array of tables: its keys -> default values (merged)."""
    if isinstance(default, dict):
        return default
    if isinstance(default, list) and default and all(isinstance(x, dict) for x in default):
        merged: dict[str, Any] = {}
        for x in default:
            merged.update(x)
        return merged
    return None


def check_keys(raw: Any, default: Any, path: str = "") -> None:
    """Every key of ``raw`` exists at the same place in ``default``; types match in kind."""
    schema = _table_keys(default)
    if schema is None:
        _check_leaf(raw, default, path)
        return
    items = [raw] if isinstance(raw, dict) else raw if isinstance(raw, list) else None
    if items is None or not all(isinstance(x, dict) for x in items):
        kind = "a table" if isinstance(default, dict) else "an array of tables"
        raise ParamsError(f"{path or 'the file'} must be {kind}, got {type(raw).__name__}")
    for i, item in enumerate(items):
        here = path if isinstance(raw, dict) else f"{path}[{i}]"
        for key, value in item.items():
            if key not in schema:
                raise ParamsError(f"unknown key '{_where(here, key)}'{did_you_mean(key, schema)}")
            check_keys(value, schema[key], _where(here, key))


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_leaf(raw: Any, default: Any, where: str) -> None:
    """A value of the kind the default has: a number where it has a number, text for text,
    a list (of the same kinds) for a list."""
    if _is_number(default):
        _number(raw, where)
    elif isinstance(default, str) and not isinstance(raw, str):
        raise ParamsError(f"{where} must be text, got {type(raw).__name__} {raw!r}")
    elif isinstance(default, list):
        if not isinstance(raw, list):
            raise ParamsError(f"{where} must be a list, got {type(raw).__name__} {raw!r}")
        if default:
            for i, x in enumerate(raw):
                _check_leaf(x, default[min(i, len(default) - 1)], f"{where}[{i}]")


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParamsError(f"{where} must be a number, got {type(v).__name__} {v!r}")
    x = float(v)
    if not math.isfinite(x):
        raise ParamsError(f"{where} must be finite, got {x}")
    return x


def _all_numbers(v: Any, where: str) -> None:
    """Every number in a nested list / table is finite (strings are left to the schema)."""
    if isinstance(v, dict):
        for k, x in v.items():
            _all_numbers(x, _where(where, k))
    elif isinstance(v, list):
        for i, x in enumerate(v):
            _all_numbers(x, f"{where}[{i}]")
    elif isinstance(v, (int, float)) and not isinstance(v, bool):
        _number(v, where)


def check_values(d: dict[str, Any]) -> None:
    """Finite numbers everywhere, the scalar ranges of _RANGES (normalised layout)."""
    _all_numbers({k: v for k, v in d.items() if k != "tunable"}, "")
    for key, lo, hi, unit, lo_incl in _RANGES:
        head, _, leaf = key.partition(".")
        if head == "bodies[]":
            targets = [(f"bodies[{i}].{leaf}", b.get(leaf)) for i, b in enumerate(d.get("bodies", []))]
        elif leaf:
            targets = [(key, (d.get(head) or {}).get(leaf))]
        else:
            targets = [(key, d.get(head))]
        for where, v in targets:
            if v is None:
                continue
            x = _number(v, where)
            if not ((x >= lo if lo_incl else x > lo) and x <= hi):
                bracket = "[" if lo_incl else "("
                raise ParamsError(f"{where} = {x:g} {unit} outside {bracket}{lo:g}, {hi:g}]")
