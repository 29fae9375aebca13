"""Vehicle overlay TOML: the identified values that replace the defaults.

An overlay holds only what was identified, in the layout of the default parameter
file (aerohook/data/params.toml):

    overlay = 1
    [rotors]       k_r, k_t, k_tau
    [servo]        k_m, iota
    [imu]          gyro_noise_density, accel_noise_density
    [calibration]  gyro_bias, accel_bias, mag_offset, mag_soft_iron
    [[bodies]]     name, mass, com, inertia   (only the bodies identified)

``aerohook sim --vehicle FILE`` and the scenarios fly it (aerohook.params.
load_vehicle); ``aerohook param push FILE`` sends the entries that are vehicle
parameters (``PARAMS`` below) over MAVLink. Writing into an existing overlay
updates it, so one file can collect the rotor, servo, inertia and IMU results.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from . import InputError
from .toml_input import read_toml

__all__ = ["PARAMS", "read", "update", "write", "to_params", "dumps"]

# overlay entry (section, key, element index or None) -> the firmware's parameter name
PARAMS: list[tuple[str, str, tuple[int, ...] | None, str]] = [
    ("rotors", "k_r", None, "ROT_KR"),
    ("rotors", "k_t", None, "ROT_KT"),
    ("rotors", "k_tau", None, "ROT_KTAU"),
    ("servo", "k_m", None, "SRV_KM"),
    ("servo", "iota", None, "SRV_IOTA"),
] + [("calibration", "gyro_bias", (i,), f"CAL_GYR_{a}OFF") for i, a in enumerate("XYZ")] \
  + [("calibration", "accel_bias", (i,), f"CAL_ACC_{a}OFF") for i, a in enumerate("XYZ")] \
  + [("calibration", "mag_offset", (i,), f"CAL_MAG_{a}OFF") for i, a in enumerate("XYZ")] \
  + [("calibration", "mag_soft_iron", (i, j), f"CAL_MAG_{'XYZ'[i]}{'XYZ'[j]}")
     for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))]


def read(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    d = read_toml(p)
    if d.get("overlay") != 1:
        raise InputError(f"{p}: not a vehicle overlay (no 'overlay = 1' line)")
    return d


def update(base: dict[str, Any], new: dict[str, Any]) -> dict[str, Any]:
    """``base`` with the sections of ``new`` merged in (bodies matched by name)."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
    out["overlay"] = 1
    for key, val in new.items():
        if key == "bodies":
            bodies = {b["name"]: b for b in out.get("bodies", [])}
            for b in val:
                bodies[b["name"]] = b
            out["bodies"] = list(bodies.values())
        elif isinstance(val, dict):
            out.setdefault(key, {}).update(val)
        else:
            out[key] = val
    return out


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        f = float(v)
        if not math.isfinite(f):
            raise InputError(f"refusing to write a non-finite value ({v!r}) into the overlay")
        return repr(int(v)) if isinstance(v, int) else repr(f)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} into TOML")


def dumps(d: dict[str, Any], header: str = "") -> str:
    lines = ["# aerohook vehicle overlay: identified values replacing data/params.toml's (SI units)"]
    if header:
        lines.append(f"# {header}")
    lines.append("overlay = 1")
    for k, v in d.items():
        if k not in ("overlay", "bodies") and not isinstance(v, dict):
            lines.append(f"{k} = {_value(v)}")
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append("")
            lines.append(f"[{k}]")
            lines += [f"{kk} = {_value(vv)}" for kk, vv in v.items()]
    for b in d.get("bodies", []):
        lines.append("")
        lines.append("[[bodies]]")
        lines += [f"{kk} = {_value(vv)}" for kk, vv in b.items()]
    return "\n".join(lines) + "\n"


def write(path: str | Path, new: dict[str, Any], header: str = "") -> dict[str, Any]:
    """Merges ``new`` into the overlay at ``path`` (created if missing) and writes it
    atomically (a failure leaves the old file as it was). Returns the whole overlay."""
    p = Path(path)
    base = read(p) if p.exists() else {"overlay": 1}
    merged = update(base, new)
    text = dumps(merged, header)
    tmp = p.with_name(p.name + ".tmp")
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp.write_text(text)
    tmp.replace(p)
    return merged


def to_params(overlay: dict[str, Any]) -> tuple[dict[str, float], list[str]]:
    """The vehicle parameters an overlay sets (name -> value) and the entries that have
    no vehicle parameter (kept on the host: bodies, noise densities)."""
    out: dict[str, float] = {}
    for sec, key, idx, name in PARAMS:
        v = overlay.get(sec, {}).get(key)
        if v is None:
            continue
        for i in idx or ():
            v = v[i]
        out[name] = float(v)
    known = {(s, k) for s, k, _, _ in PARAMS}
    rest = [f"{s}.{k}" for s, sec in overlay.items() if isinstance(sec, dict) for k in sec if (s, k) not in known]
    rest += [f"bodies.{b['name']}" for b in overlay.get("bodies", [])]
    return out, rest
