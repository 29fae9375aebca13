"""The firmware's pick-and-place mission (firmware/src/mission/) through
build/host/libah_fw.so (`make fwlib`): estimated state + commands + time in,
position / yaw / joint setpoints and the phase out (see mission.h for the phases)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from . import fwlib

# the C surface, read from the header the library is compiled with
_CDEF = fwlib.header_cdef("mission_api.h")

__all__ = ["Mission", "MissionOutput", "PHASES", "ABORTS", "default_description", "default_config"]

# order of ah::mission::Phase / Abort (mission.h)
PHASES = ("idle", "takeoff", "fly_to_pallet", "descend", "lower_hook", "lift", "carry", "place", "release",
          "return", "land", "done", "abort_hold", "abort_land")
ABORTS = ("none", "command", "estimator_fault", "link_loss", "timeout", "not_caught", "not_placed")
_START = ("ok", "busy", "bad_description", "not_ready")
_VEC3 = ("pallet", "place")

_lib_cache: tuple | None = None


def _lib():
    global _lib_cache
    if _lib_cache is None:
        _lib_cache = fwlib.load(_CDEF)
    return _lib_cache


def _fields(ctype: str) -> list[str]:
    ffi, _ = _lib()
    return [name for name, _ in ffi.typeof(ctype).fields]


def default_description() -> dict[str, Any]:
    """The firmware's default mission description (pallet/place as 3-lists)."""
    ffi, lib = _lib()
    d = ffi.new("ahmis_description_t *")
    lib.ahmis_default_description(d)
    return {k: (list(getattr(d, k)) if k in _VEC3 else float(getattr(d, k)))
            for k in _fields("ahmis_description_t")}


def default_config() -> dict[str, float]:
    ffi, lib = _lib()
    c = ffi.new("ahmis_config_t *")
    lib.ahmis_default_config(c)
    return {k: float(getattr(c, k)) for k in _fields("ahmis_config_t")}


@dataclass(frozen=True)
class MissionOutput:
    position: np.ndarray      # (3,) setpoint {W} [m]
    velocity: np.ndarray      # (3,) feed-forward [m/s]
    yaw: float
    joints: np.ndarray        # (2,) joint targets [rad]
    phase: str
    abort: str
    armed: bool
    loaded: bool
    success: bool
    load_mass: float          # supported mass above the empty-hook baseline [kg]


class Mission:
    """One mission state machine in memory owned by this object.

    ``config`` overrides fields of the firmware's default Config (unknown keys or
    non-finite values raise ValueError)."""

    def __init__(self, **config: float):
        ffi, lib = _lib()
        self._ffi, self._lib = ffi, lib
        cfg = ffi.new("ahmis_config_t *")
        lib.ahmis_default_config(cfg)
        names = set(_fields("ahmis_config_t"))
        for k, v in config.items():
            if k not in names:
                raise ValueError(f"unknown mission config field {k!r} (known: {sorted(names)})")
            if not math.isfinite(float(v)):
                raise ValueError(f"mission config {k} must be finite, got {v!r}")
            setattr(cfg, k, float(v))
        self._mem = ffi.new("char[]", int(lib.ahmis_size()) + 16)
        # the Mission holds doubles and a uint64: place it on an 8-byte boundary
        addr = int(ffi.cast("uintptr_t", self._mem))
        self._ptr = ffi.cast("void *", addr + (-addr % 16))
        lib.ahmis_init(self._ptr, cfg)
        self._in = ffi.new("ahmis_input_t *")
        self._out = ffi.new("ahmis_output_t *")
        self._desc = ffi.new("ahmis_description_t *")
        self._in.est_ok = self._in.link_ok = 1
        self._in.load_flag = -1
        # zero-copy views used by the closed loop's fast path
        self.out_pos = np.frombuffer(ffi.buffer(self._out.pos), dtype=np.float64)
        self.out_vel = np.frombuffer(ffi.buffer(self._out.vel), dtype=np.float64)
        self.out_joints = np.frombuffer(ffi.buffer(self._out.joints), dtype=np.float64)

    # ---- input -------------------------------------------------------------------
    def _fill(self, now_us: int, pos, vel, joints, est_ok: bool, link_ok: bool, thrust_z: float, accel_z: float,
              load_flag: int | None) -> None:
        if not isinstance(now_us, (int, np.integer)) or now_us < 0:
            raise ValueError(f"now_us must be a non-negative integer, got {now_us!r}")
        i = self._in
        i.now_us = int(now_us)
        i.pos = [float(v) for v in pos]
        i.vel = [float(v) for v in vel]
        i.joints = [float(v) for v in joints]
        i.est_ok, i.link_ok = int(bool(est_ok)), int(bool(link_ok))
        i.thrust_z, i.accel_z = float(thrust_z), float(accel_z)
        i.load_flag = -1 if load_flag is None else int(bool(load_flag))

    def start(self, description: dict[str, Any], now_us: int, pos: Sequence[float], vel=(0.0, 0.0, 0.0),
              joints=(0.0, 0.0), est_ok: bool = True, link_ok: bool = True) -> str:
        """'ok', 'busy', 'bad_description' or 'not_ready'. Missing keys take the defaults."""
        d = {**default_description(), **description}
        unknown = set(d) - set(_fields("ahmis_description_t"))
        if unknown:
            raise ValueError(f"unknown mission description fields {sorted(unknown)}")
        for k, v in d.items():
            if k in _VEC3:
                a = np.asarray(v, dtype=np.float64)
                if a.shape != (3,):
                    raise ValueError(f"{k} must hold 3 numbers, got shape {a.shape}")
                setattr(self._desc, k, a.tolist())
            else:
                setattr(self._desc, k, float(v))
        self._fill(now_us, pos, vel, joints, est_ok, link_ok, 0.0, 0.0, None)
        return _START[self._lib.ahmis_start(self._ptr, self._desc, self._in)]

    def abort(self) -> None:
        self._lib.ahmis_abort(self._ptr)

    def step(self, now_us: int, pos, vel, joints=(0.0, 0.0), *, est_ok: bool = True, link_ok: bool = True,
             thrust_z: float = float("nan"), accel_z: float = 0.0, load_flag: bool | None = None) -> MissionOutput:
        self._fill(now_us, pos, vel, joints, est_ok, link_ok, thrust_z, accel_z, load_flag)
        self._lib.ahmis_step(self._ptr, self._in, self._out)
        return self.output()

    def step_fast(self, now_us: int, pos, vel, joints, thrust_z: float, accel_z: float,
                  est_ok: bool = True, link_ok: bool = True) -> int:
        """Closed-loop hot path: no validation, no copies; returns the phase index and
        leaves the setpoints in out_pos / out_vel / out_joints (views) and ``yaw``."""
        i = self._in
        i.now_us = now_us
        i.pos, i.vel, i.joints = pos, vel, joints
        i.est_ok, i.link_ok = est_ok, link_ok
        i.thrust_z, i.accel_z = thrust_z, accel_z
        self._lib.ahmis_step(self._ptr, i, self._out)
        return self._out.phase

    @property
    def yaw(self) -> float:
        return float(self._out.yaw)

    @property
    def armed(self) -> bool:
        return bool(self._out.armed)

    @property
    def phase(self) -> str:
        return PHASES[self._out.phase]

    def output(self) -> MissionOutput:
        self._lib.ahmis_output(self._ptr, self._out)
        o = self._out
        return MissionOutput(position=self.out_pos.copy(), velocity=self.out_vel.copy(), yaw=float(o.yaw),
                             joints=self.out_joints.copy(), phase=PHASES[o.phase], abort=ABORTS[o.abort_cause],
                             armed=bool(o.armed), loaded=bool(o.loaded), success=bool(o.success),
                             load_mass=float(o.load_mass))

    @staticmethod
    def valid(description: dict[str, Any]) -> bool:
        ffi, lib = _lib()
        d = ffi.new("ahmis_description_t *")
        for k, v in {**default_description(), **description}.items():
            setattr(d, k, [float(x) for x in v] if k in _VEC3 else float(v))
        return bool(lib.ahmis_valid(d))
