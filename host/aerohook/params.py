"""Vehicle parameters from the single default parameter file (SPEC sections 4 and 6).

``default()`` reads ``aerohook/data/params.toml``; ``Params.to_dict()`` gives the
plain nested dict of SPEC section 6 (plus extra keys); ``Params.to_c()`` fills the
C core's ``ah_vehicle_t`` so every C model sees exactly the same numbers. The TOML
layout and the struct's fields are mapped once, in ``aerohook.vehicle_fields``,
which the firmware's defaults generator reads as well.
"""
from __future__ import annotations

import copy
import math
import re
import sys
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .params_check import ParamsError, check_keys, check_values
from .vehicle_fields import assignments, normalize

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib  # type: ignore[no-redef]

__all__ = ["Params", "ParamsError", "default", "load", "load_vehicle", "apply_overlay", "DEFAULT_FILE"]

DEFAULT_FILE = "params.toml"


class Params:
    """The vehicle's physical parameters; a thin, validated wrapper over a nested dict."""

    def __init__(self, data: dict[str, Any]):
        self._d = copy.deepcopy(data)
        self._validate()

    # ---- construction -------------------------------------------------------------
    @classmethod
    def from_toml(cls, path: str | Path, schema: dict[str, Any] | None = None) -> "Params":
        """Parameters from a TOML file; ParamsError (one line, naming the file and the
        key) for anything that is not a vehicle. ``schema``: the raw default file, whose
        keys are the only ones allowed (None: no key check)."""
        raw = _read_toml(Path(path))
        if schema is not None:
            try:
                check_keys(raw, schema)
            except ParamsError as e:
                raise ParamsError(f"{path}: {e}") from None
        try:
            d = normalize(raw)
        except KeyError as e:
            raise ParamsError(f"{path}: missing key {e}") from None
        except (TypeError, ValueError, AttributeError) as e:
            raise ParamsError(f"{path}: wrong type: {e}") from None
        try:
            return cls(d)
        except ParamsError as e:
            raise ParamsError(f"{path}: {e}") from None

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Params":
        """Inverse of ``to_dict`` (any extra keys are kept)."""
        return cls(d)

    # ---- views --------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict in SI (lists, floats): SPEC section 6 keys plus extras."""
        return copy.deepcopy(self._d)

    def __getitem__(self, key: str) -> Any:
        return self._d[key]

    @property
    def total_mass(self) -> float:
        return float(sum(b["mass"] for b in self._d["bodies"]))

    def hover_throttle(self) -> float:
        """Throttle [%] at which four rotors carry the total weight (eq 3.24)."""
        r = self._d["rotors"]
        w = math.sqrt(self.total_mass * self._d["gravity"] / (4.0 * r["k_t"]))
        return w / r["k_r"]

    def to_c(self):
        """A freshly allocated ``ah_vehicle_t *`` (cffi) holding these parameters."""
        from .core.ffi import check, ffi, lib

        p = ffi.new("ah_vehicle_t *")
        for field, value in assignments(self._d):  # the table tools/gen_params_c.py writes as C
            _set_field(p, field, value)
        check(lib.ah_vehicle_check(p), "ah_vehicle_check")
        return p

    # ---- checks -------------------------------------------------------------------
    def _validate(self) -> None:
        try:
            self._validate_layout()
        except (KeyError, TypeError) as e:
            raise ParamsError(f"parameter set: missing or mistyped {e}") from None

    def _validate_layout(self) -> None:
        d = self._d
        for key in ("gravity", "bodies", "dh", "rotors", "joints", "drag", "servo", "camera", "imu"):
            if key not in d:
                raise ParamsError(f"parameter set lacks '{key}'")
        check_values(d)
        names = [b["name"] for b in d["bodies"]]
        if names != ["base", "link1", "link2"]:
            raise ParamsError(f"bodies must be base, link1, link2 in that order, got {names}")
        for b in d["bodies"]:
            inertia = np.asarray(b["inertia"], dtype=float)
            if not b["mass"] > 0:
                raise ParamsError(f"body {b['name']}: mass must be > 0, got {b['mass']}")
            if inertia.shape != (3, 3) or not np.allclose(inertia, inertia.T):
                raise ParamsError(f"body {b['name']}: inertia must be a symmetric 3x3 matrix")
            if np.any(np.linalg.eigvalsh(inertia) <= 0):
                raise ParamsError(f"body {b['name']}: inertia must be positive definite")
        if len(d["dh"]) != 3:
            raise ParamsError("dh must hold three rows (joint 1, joint 2, hook)")
        r = d["rotors"]
        if np.asarray(r["positions"]).shape != (4, 3) or len(r["spin"]) != 4:
            raise ParamsError("rotors.positions must be 4x3 and rotors.spin 4 long")
        for k in ("k_r", "k_t", "k_tau"):
            if not r[k] > 0:
                raise ParamsError(f"rotors.{k} must be > 0, got {r[k]}")


_PATH_STEP = re.compile(r"(\w+)|\[(\d+)\]")


def _set_field(p, field: str, value: float) -> None:
    """``p.<field> = value`` for a field path such as ``bodies[1].com[2]``."""
    steps = [(name, int(idx)) if idx else (name, None) for name, idx in _PATH_STEP.findall(field)]
    obj = p
    for k, (name, idx) in enumerate(steps):
        last = k == len(steps) - 1
        if idx is None:
            if last:
                setattr(obj, name, value)
            else:
                obj = getattr(obj, name)
        elif last:
            obj[idx] = value
        else:
            obj = obj[idx]


def _read_toml(path: Path) -> dict[str, Any]:
    """The TOML table of a parameter file, or a ParamsError that says what is wrong."""
    if not path.exists():
        raise ParamsError(f"parameter file {path}: no such file")
    if path.is_dir():
        raise ParamsError(f"parameter file {path}: is a directory")
    try:
        data = path.read_bytes()
    except OSError as e:
        raise ParamsError(f"parameter file {path}: [Errno {e.errno}] {e.strerror}") from None
    if not data.strip():
        raise ParamsError(f"parameter file {path}: is empty")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = ""
    if not text or "\x00" in text:
        raise ParamsError(f"parameter file {path}: not a text file (binary data)")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParamsError(f"parameter file {path}: not valid TOML: {e}") from None


def _default_raw() -> dict[str, Any]:
    ref = resources.files("aerohook").joinpath("data", DEFAULT_FILE)
    return tomllib.loads(ref.read_text(encoding="utf-8"))


def load(path: str | Path) -> Params:
    """Parameters from a TOML file in the layout of the default file (its keys only)."""
    return Params.from_toml(path, schema=_default_raw())


def default() -> Params:
    """The default vehicle parameters (SPEC section 4)."""
    ref = resources.files("aerohook").joinpath("data", DEFAULT_FILE)
    with resources.as_file(ref) as path:
        return Params.from_toml(path)


# sections of a vehicle overlay (``aerohook identify ... --write-vehicle``) and the keys
# each may replace; [[bodies]] entries replace the body of the same name
_OVERLAY_KEYS = {
    "rotors": ("k_r", "k_t", "k_tau", "lag", "battery_nominal"),
    "servo": ("k_m", "iota", "viscous", "coulomb"),
    "imu": ("gyro_noise_density", "accel_noise_density", "gyro_bias_walk", "accel_bias_walk"),
    "drag": ("linear",),
    "calibration": ("gyro_bias", "accel_bias", "gyro_noise_std", "accel_noise_std", "mag_offset", "mag_soft_iron"),
}


def apply_overlay(base: Params, overlay: dict[str, Any]) -> Params:
    """``base`` with the entries of a vehicle overlay replaced (validated again).
    ValueError names an entry the overlay may not set."""
    d = base.to_dict()
    for sec, val in overlay.items():
        if sec == "overlay":
            continue
        if sec == "bodies":
            names = [b["name"] for b in d["bodies"]]
            for b in val:
                if b.get("name") not in names:
                    raise ValueError(f"overlay body {b.get('name')!r}: not one of {', '.join(names)}")
                tgt = d["bodies"][names.index(b["name"])]
                for k in ("mass", "com", "inertia"):
                    if k in b:
                        tgt[k] = copy.deepcopy(b[k])
            continue
        if sec not in _OVERLAY_KEYS or not isinstance(val, dict):
            raise ValueError(f"overlay section [{sec}] is not a vehicle section ({', '.join(_OVERLAY_KEYS)}, bodies)")
        for k, v in val.items():
            if k not in _OVERLAY_KEYS[sec]:
                raise ValueError(f"overlay entry {sec}.{k} is not one of {', '.join(_OVERLAY_KEYS[sec])}")
            d.setdefault(sec, {})[k] = copy.deepcopy(v)
    return Params.from_dict(d)


def load_vehicle(path: str | Path, base: Params | None = None) -> Params:
    """The default parameters (or ``base``) with the vehicle overlay TOML at ``path`` applied."""
    with open(path, "rb") as fh:
        raw = tomllib.load(fh)
    if raw.get("overlay") != 1:
        raise ValueError(f"{path}: not a vehicle overlay (no 'overlay = 1' line)")
    return apply_overlay(base or default(), raw)
