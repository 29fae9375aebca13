"""Perturbations of a firmware-in-the-loop pick-and-place that nobody tuned the stack to,
as ``aerohook sim --scenario pick_and_place --sitl --runs N`` takes them:

    --wind MEAN,TURB,GUST    mean wind [m/s] (heading drawn per run), turbulence std per
                             horizontal axis [m/s] (vertical: half of it, as low-altitude
                             turbulence models have it, MIL-F-8785C), and a 1-cosine gust of
                             GUST [m/s] peak along the mean wind's heading, lasting GUST_S,
                             starting at a time drawn per run in GUST_WINDOW_S
    --gyro-bias-step RAD_S@T the gyro bias of both IMU chips steps by RAD_S [rad/s] about an
                             axis drawn per run (what an IMU failover can do) at T [s]
    --camera-latency S       the companion's frames arrive S seconds after their exposure,
                             stamped with the exposure time (VISION_POSITION_ESTIMATE usec,
                             LANDING_TARGET time_usec)
    --camera-hz HZ           camera frame rate
    --camera-flips P         probability that a frame's marker pose is flipped (ah_sens_camera)
    --pallet-offset M        the pallet really lies M from where the mission is told, in a
                             direction drawn per run; the companion's pallet camera
                             (``PalletCamera``) reports it as LANDING_TARGET when in view

Every draw comes from (campaign seed, run index) (``draw_perturbations``), so a run is
the same whatever engine or worker count runs it. ``Perturbations`` is what the flags
hold; ``apply`` turns one run's draws into the ``SitlConfig``, the ``MissionPlan`` and
an ``on_step`` hook for ``sitl_mission.run``. The wind is the World's own (evaluated in C
every step), the camera latency and flips are the compiled stepper's; the hooks say at
which step they next have something to do (``due_step``), so the mission flies in
compiled spans with the hooks at their edges, step for step what the loop does.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Callable

__all__ = ["Perturbations", "PerturbError", "parse_wind", "parse_bias_step", "draw_perturbations", "apply",
           "PalletCamera", "BiasStep", "Hooks", "GUST_S", "GUST_WINDOW_S"]

GUST_S = 2.0                    # duration of the 1-cosine gust [s]
GUST_WINDOW_S = (8.0, 40.0)     # its start is drawn uniformly here [s of simulated time]
MAX_LATENCY_S = 2.0
MAX_CAMERA_HZ = 200.0
_LANDING_TARGET_TYPE_VISION_FIDUCIAL = 2   # MAVLink common LANDING_TARGET_TYPE: the pallet's markers
MAX_PALLET_OFFSET = 2.0


class PerturbError(ValueError):
    """A perturbation value that cannot be flown: a user error (one line, exit 2)."""


@dataclass
class Perturbations:
    wind: tuple[float, float, float] | None = None        # (mean, turbulence, gust) [m/s]
    gyro_bias_step: tuple[float, float] | None = None     # (rad/s, at t [s])
    camera_latency: float | None = None                   # [s]
    camera_hz: float | None = None
    camera_flips: float | None = None                     # probability
    pallet_offset: float | None = None                    # [m]

    def active(self) -> bool:
        return any(v is not None for v in asdict(self).values())

    def validate(self) -> "Perturbations":
        if self.wind is not None:
            if len(self.wind) != 3 or not all(math.isfinite(v) and v >= 0.0 for v in self.wind):
                raise PerturbError(f"--wind: MEAN,TURB,GUST must be three finite numbers >= 0 m/s, got {self.wind}")
        if self.gyro_bias_step is not None:
            b, t = self.gyro_bias_step
            if not (math.isfinite(b) and abs(b) <= 1.0 and math.isfinite(t) and t >= 0.0):
                raise PerturbError(f"--gyro-bias-step: need |RAD_S| <= 1 rad/s and T >= 0 s, got {b}@{t}")
        if self.camera_latency is not None and not (math.isfinite(self.camera_latency)
                                                    and 0.0 <= self.camera_latency <= MAX_LATENCY_S):
            raise PerturbError(f"--camera-latency: need 0 <= S <= {MAX_LATENCY_S:g} s, got {self.camera_latency}")
        if self.camera_hz is not None and not (math.isfinite(self.camera_hz) and 0.0 < self.camera_hz <= MAX_CAMERA_HZ):
            raise PerturbError(f"--camera-hz: need 0 < HZ <= {MAX_CAMERA_HZ:g}, got {self.camera_hz}")
        if self.camera_flips is not None and not (math.isfinite(self.camera_flips) and 0.0 <= self.camera_flips <= 1.0):
            raise PerturbError(f"--camera-flips: need a probability 0 <= P <= 1, got {self.camera_flips}")
        if self.pallet_offset is not None and not (math.isfinite(self.pallet_offset)
                                                   and 0.0 <= self.pallet_offset <= MAX_PALLET_OFFSET):
            raise PerturbError(f"--pallet-offset: need 0 <= M <= {MAX_PALLET_OFFSET:g} m, got {self.pallet_offset}")
        return self

    def to_dict(self) -> dict[str, Any]:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items() if v is not None}

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None) -> "Perturbations":
        d = dict(d or {})
        for k in ("wind", "gyro_bias_step"):
            if d.get(k) is not None:
                d[k] = tuple(float(v) for v in d[k])
        return cls(**d).validate()

    def scaled(self, k: float) -> "Perturbations":
        """Every perturbation at ``k`` times its strength (rates: the frame interval
        stretched by 1/k around the nominal 30 Hz; bias step time unchanged)."""
        from .sitl import SitlConfig

        hz0 = SitlConfig().camera_hz
        return Perturbations(
            wind=None if self.wind is None else tuple(k * v for v in self.wind),
            gyro_bias_step=None if self.gyro_bias_step is None else (k * self.gyro_bias_step[0],
                                                                     self.gyro_bias_step[1]),
            camera_latency=None if self.camera_latency is None else k * self.camera_latency,
            camera_hz=None if self.camera_hz is None else 1.0 / (1.0 / hz0 + k * (1.0 / self.camera_hz - 1.0 / hz0)),
            camera_flips=None if self.camera_flips is None else k * self.camera_flips,
            pallet_offset=None if self.pallet_offset is None else k * self.pallet_offset).validate()


def _floats(text: str, n: int, flag: str, what: str) -> list[float]:
    parts = text.split(",")
    try:
        if len(parts) != n:
            raise ValueError
        return [float(p) for p in parts]
    except ValueError:
        raise PerturbError(f"{flag} expects {what}, got {text!r}") from None


def parse_wind(text: str) -> tuple[float, float, float]:
    a, b, c = _floats(text, 3, "--wind", "MEAN,TURB,GUST in m/s (e.g. 3,1,3)")
    return a, b, c


def parse_bias_step(text: str) -> tuple[float, float]:
    b, at, t = text.partition("@")
    if not at:
        raise PerturbError(f"--gyro-bias-step expects RAD_S@T (e.g. 0.05@30), got {text!r}")
    try:
        return float(b), float(t)
    except ValueError:
        raise PerturbError(f"--gyro-bias-step expects RAD_S@T (e.g. 0.05@30), got {text!r}") from None


def draw_perturbations(p: Perturbations, seed: int, run: int) -> dict[str, float]:
    """The run's draws for ``p`` (runs.csv columns), from their own stream of (seed, run):
    adding a perturbation never changes the campaign's other draws."""
    import numpy as np

    rng = np.random.default_rng(np.random.SeedSequence([seed, run, 2]))
    wind_h, gust_t = rng.uniform(0.0, 2.0 * math.pi), rng.uniform(*GUST_WINDOW_S)
    axis = rng.standard_normal(3)
    axis /= np.linalg.norm(axis)
    off_h = rng.uniform(0.0, 2.0 * math.pi)
    out: dict[str, float] = {}
    if p.wind is not None:
        out.update(wind_mean_m_s=p.wind[0], wind_turb_m_s=p.wind[1], wind_gust_m_s=p.wind[2],
                   wind_heading_rad=float(wind_h), gust_start_s=float(gust_t))
    if p.gyro_bias_step is not None:
        b, t = p.gyro_bias_step
        out.update(bias_step_x=float(b * axis[0]), bias_step_y=float(b * axis[1]), bias_step_z=float(b * axis[2]),
                   bias_step_at_s=float(t))
    if p.camera_latency is not None:
        out["camera_latency_s"] = float(p.camera_latency)
    if p.camera_hz is not None:
        out["camera_hz"] = float(p.camera_hz)
    if p.camera_flips is not None:
        out["camera_flips"] = float(p.camera_flips)
    if p.pallet_offset is not None:
        out.update(pallet_offset_m=float(p.pallet_offset), pallet_offset_dx_m=float(p.pallet_offset * math.cos(off_h)),
                   pallet_offset_dy_m=float(p.pallet_offset * math.sin(off_h)))
    return out


class PalletCamera:
    """The vision companion's view of the pallet: LANDING_TARGET (MAV_FRAME_LOCAL_NED, the
    pallet frame's pose, as ``vision run`` packs it) at the camera's rate while the pallet
    centre is inside the down-looking camera's field of view (the thesis camera: K of
    eq 4.8, 2328 x 1748 px, half angles 33.4 x 26.4 deg), with a position noise growing
    with range (``sigma_per_m`` [m/m]), delivered ``latency`` s after exposure and stamped
    with it. The hanging arm does not occlude it (the hook is under the base)."""

    HALF_X = math.atan(1164.0 / 1764.6)
    HALF_Y = math.atan(874.0 / 1764.6)
    MIN_RANGE = 0.12   # [m] closer than this the markers do not fit the frame
    MARKER_DZ = 0.05   # [m] the marker plane above the pallet's origin

    def __init__(self, hz: float, latency: float, seed: int, sigma_per_m: float = 0.004,
                 yaw_sigma: float = 0.01) -> None:
        import numpy as np

        self.period_us = int(round(1e6 / hz))
        self.latency_us = int(round(latency * 1e6))
        self.sigma_per_m, self.yaw_sigma = sigma_per_m, yaw_sigma
        self.rng = np.random.default_rng((seed ^ 0x9A11E7) & 0x7FFFFFFF)
        self.next_us = 0
        self.queue: list[tuple[int, bytes]] = []
        self.sent = 0
        # normals drawn ahead for a compiled span and not used there yet (4 per frame seen): the
        # Python model takes them first, so the stream is the same whoever makes the frames
        self.ahead = np.empty(0)
        self.ahead_i = 0
        self.attached: Any = None  # the Sitl's Lockstep while the compiled span makes the frames

    def attach_to(self, lockstep: Any) -> None:
        """Make the frames inside the compiled spans of ``lockstep`` (``Lockstep.attach_pallet``):
        this hook then does nothing until ``lockstep.detach_pallet()``."""
        lockstep.attach_pallet(self)

    def _normals4(self) -> Any:
        if self.ahead_i < len(self.ahead):
            self.ahead_i += 4
            return self.ahead[self.ahead_i - 4:self.ahead_i]
        return self.rng.standard_normal(4)

    def visible(self, tr) -> tuple[bool, float]:
        import numpy as np

        from .sitl import _world_to_body

        p = np.asarray(tr.pallet_pos_W, float)
        d_W = (p[0] - tr.xi[0], p[1] - tr.xi[1], p[2] + self.MARKER_DZ - tr.xi[2])   # to the marker plane
        x, y, z = _world_to_body(tr.xi[3:7].tolist(), d_W)
        rng = math.sqrt(x * x + y * y + z * z)
        if z >= -self.MIN_RANGE:
            return False, rng
        return abs(x / -z) < math.tan(self.HALF_X) and abs(y / -z) < math.tan(self.HALF_Y), rng

    def due_step(self, k: int, sitl) -> int | None:
        """The next step after k (step k runs at sitl.t_us) with a frame to take or deliver."""
        if self.attached is not None:
            return None
        due = min(self.next_us, self.queue[0][0]) if self.queue else self.next_us
        dt_us = sitl.cfg.dt_us
        return k + max(1, -(-(due - sitl.t_us) // dt_us))

    def frame(self, tr, rng: float, t_us: int, pi, n) -> bytes:
        """The packed LANDING_TARGET of the pallet seen at ``rng`` [m] at t_us, from the
        companion's MAVLink sender ``pi`` and 4 standard normals ``n``."""
        import numpy as np

        from ..vision.pipeline import pallet_fields

        p = np.asarray(tr.pallet_pos_W, float) + np.array([n[0], n[1], 0.3 * n[2]]) * self.sigma_per_m * rng
        yaw = float(tr.pallet_yaw) + self.yaw_sigma * n[3]
        c, s = math.cos(yaw), math.sin(yaw)
        pp, q = pallet_fields(p, np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]))
        m = pi.landing_target_encode(t_us, 0, 1, 0.0, 0.0, float(rng), 0.0, 0.0, *pp, q,
                                     _LANDING_TARGET_TYPE_VISION_FIDUCIAL, 1)
        return bytes(m.pack(pi))

    def __call__(self, t: float, sitl, gs) -> None:
        from .sitl import LINK_COMPANION

        if self.attached is not None:
            return
        tr = sitl.truth
        if sitl.t_us >= self.next_us:
            self.next_us += self.period_us
            seen, rng = (False, 0.0) if tr.pallet_carried else self.visible(tr)
            if seen:
                self.queue.append((sitl.t_us + self.latency_us, self.frame(tr, rng, sitl.t_us, sitl.pi,
                                                                           self._normals4())))
        while self.queue and self.queue[0][0] <= sitl.t_us:
            _, buf = self.queue.pop(0)
            sitl.send(LINK_COMPANION, buf)
            self.sent += 1


class BiasStep:
    """The gyro bias of both IMU chips steps by ``step`` [rad/s] at ``at`` [s of mission time]."""

    def __init__(self, step: tuple[float, float, float], at: float) -> None:
        self.step, self.at, self.done = step, at, False

    def __call__(self, t: float, sitl, gs) -> None:
        if not self.done and t >= self.at:
            b, d = sitl.cfg.gyro_bias, self.step
            sitl.cfg.gyro_bias = (b[0] + d[0], b[1] + d[1], b[2] + d[2])
            self.done = True

    def due_step(self, k: int, sitl) -> int | None:
        if self.done:
            return None
        from .sitl_mission_spans import step_at

        return max(k + 1, step_at(self.at, sitl.cfg.dt_us * 1e-6))


class Hooks:
    """Several on_step hooks as one, due at the earliest of their steps."""

    def __init__(self, hooks: list) -> None:
        self.hooks = hooks

    def __call__(self, t: float, sitl, gs) -> None:
        for h in self.hooks:
            h(t, sitl, gs)

    def due_step(self, k: int, sitl) -> int | None:
        due = [d for d in (h.due_step(k, sitl) for h in self.hooks) if d is not None]
        return min(due) if due else None

    def attach_to(self, lockstep: Any) -> None:
        for h in self.hooks:
            if hasattr(h, "attach_to"):
                h.attach_to(lockstep)


def apply(draws: dict[str, float], cfg, plan, seed: int) -> Callable[[float, Any, Any], None] | None:
    """One run's perturbation draws onto its SitlConfig and MissionPlan (in place); the
    on_step hook the run needs (bias step, pallet camera) or None."""
    from .world import Wind

    hooks: list[Callable[[float, Any, Any], None]] = []
    if "wind_mean_m_s" in draws:
        v, turb, gust, h = (draws["wind_mean_m_s"], draws["wind_turb_m_s"], draws["wind_gust_m_s"],
                            draws["wind_heading_rad"])
        u = (math.cos(h), math.sin(h))
        base = cfg.wind
        cfg.wind = Wind(mean_W=(base.mean_W[0] + v * u[0], base.mean_W[1] + v * u[1], base.mean_W[2]),
                        gust_amp_W=(gust * u[0], gust * u[1], 0.0), gust_start=draws["gust_start_s"],
                        gust_duration=GUST_S if gust > 0 else 0.0, turb_sigma=(turb, turb, 0.5 * turb))
    if "camera_latency_s" in draws:
        cfg.camera_latency_s = draws["camera_latency_s"]
    if "camera_hz" in draws:
        cfg.camera_hz = draws["camera_hz"]
    if "camera_flips" in draws:
        cfg.camera_p_flip = draws["camera_flips"]
    if "bias_step_at_s" in draws:
        hooks.append(BiasStep((draws["bias_step_x"], draws["bias_step_y"], draws["bias_step_z"]),
                              draws["bias_step_at_s"]))
    if "pallet_offset_m" in draws:
        told = plan.pallet
        plan.world_pallet = (told[0] + draws["pallet_offset_dx_m"], told[1] + draws["pallet_offset_dy_m"], told[2])
        hooks.append(PalletCamera(cfg.camera_hz, getattr(cfg, "camera_latency_s", 0.0), seed))
    if not hooks:
        return None
    return hooks[0] if len(hooks) == 1 else Hooks(hooks)
