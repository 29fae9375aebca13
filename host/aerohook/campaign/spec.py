"""What a campaign is (scenario, runs, seed, swept quantities) and what each run draws.

A run's randomness comes only from (campaign seed, run index) through numpy's
``SeedSequence([seed, run])``: the same campaign gives the same runs whatever the
engine, the worker count or the order the runs finish in, and ``--resume`` can redo
exactly the runs that are missing.

Swept quantities (``--vary NAME=LO:HI``, each drawn uniformly per run):

    payload_mass    the pallet's true mass [kg] (the mission is told the nominal one)
    wind            mean wind speed [m/s], its heading drawn uniformly as well
    sensor_noise    factor on every sensor model's noise (the controller then flies on the estimator)
    pallet_offset   distance of the pallet from its nominal spot [m], heading drawn uniformly
    <vehicle path>  any number of the vehicle parameters (params.toml), as a dotted path into
                    ``Params.to_dict()``: ``rotors.k_t``, ``bodies.1.mass``, ``drag.linear.2``;
                    set on the simulated plant (the controller keeps the nominal vehicle)
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["CampaignSpec", "SCENARIOS", "NAMED_VARIABLES", "SpecError", "parse_vary", "run_seed", "draw",
           "vehicle_path_value"]

# campaign scenarios: name -> (has a pallet, can fly with the firmware in the loop)
SCENARIOS: dict[str, tuple[bool, bool]] = {"pick_and_place": (True, True), "hover": (False, False)}
NAMED_VARIABLES = ("payload_mass", "wind", "sensor_noise", "pallet_offset")
_PALLET_ONLY = ("payload_mass", "pallet_offset")
PERTURB = 0.10          # default +-10 % on the plant's masses, inertias, k_t (and the pallet's mass)
PALLET_OFFSET = 0.20    # default: the pallet uniformly within this radius of its nominal spot [m]


class SpecError(ValueError):
    """A campaign that cannot run (bad --runs, scenario, --vary): a user error."""


@dataclass
class CampaignSpec:
    scenario: str = "pick_and_place"
    runs: int = 100
    seed: int = 0
    vary: dict[str, tuple[float, float]] = field(default_factory=dict)
    sitl: bool = False            # firmware in the loop (Sitl) instead of the closed loop without it
    hover_s: float = 4.0          # hover scenario: seconds of the RMS window (after runner.HOVER_SETTLE_S)
    # perturbations of the firmware-in-the-loop run (aerohook.sim.perturb.Perturbations.to_dict())
    perturb: dict[str, Any] = field(default_factory=dict)

    def validate(self) -> "CampaignSpec":
        if self.scenario not in SCENARIOS:
            raise SpecError(f"unknown campaign scenario {self.scenario!r} (campaigns run: {', '.join(SCENARIOS)})")
        if not isinstance(self.runs, int) or self.runs < 1:
            raise SpecError(f"--runs must be >= 1, got {self.runs}")
        if self.sitl and not SCENARIOS[self.scenario][1]:
            raise SpecError(f"campaign scenario {self.scenario!r} has no firmware-in-the-loop (--sitl) variant")
        if self.perturb:
            from ..sim.perturb import Perturbations, PerturbError

            if not (self.sitl and SCENARIOS[self.scenario][0]):
                raise SpecError("--wind, --gyro-bias-step, --camera-* and --pallet-offset perturb the firmware-in-the-"
                                "loop pick-and-place: use them with --scenario pick_and_place --sitl")
            try:
                Perturbations.from_dict(self.perturb)
            except (PerturbError, TypeError) as exc:
                raise SpecError(str(exc)) from None
        for name, (lo, hi) in self.vary.items():
            if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
                raise SpecError(f"--vary {name}: need finite LO <= HI, got {lo}:{hi}")
            if name in _PALLET_ONLY and not SCENARIOS[self.scenario][0]:
                raise SpecError(f"--vary {name}: scenario {self.scenario!r} flies without a pallet")
            if name not in NAMED_VARIABLES:
                vehicle_path_value(name)  # raises SpecError for an unknown one
            if name in ("payload_mass", "sensor_noise", "pallet_offset", "wind") and lo < 0:
                raise SpecError(f"--vary {name}: must be >= 0, got {lo}:{hi}")
        return self

    def to_json(self) -> str:
        d = asdict(self)
        d["vary"] = {k: list(v) for k, v in self.vary.items()}
        return json.dumps(d, indent=2)

    @classmethod
    def from_json(cls, text: str) -> "CampaignSpec":
        d = json.loads(text)
        d["vary"] = {k: (float(v[0]), float(v[1])) for k, v in d.get("vary", {}).items()}
        return cls(**d).validate()


def parse_vary(items: list[str] | None) -> dict[str, tuple[float, float]]:
    """``["wind=0:6", "rotors.k_t=9e-6:1.1e-5"]`` -> {name: (lo, hi)}."""
    out: dict[str, tuple[float, float]] = {}
    for item in items or []:
        name, eq, rng = item.partition("=")
        lo_s, colon, hi_s = rng.partition(":")
        try:
            if not (eq and colon and name):
                raise ValueError
            lo, hi = float(lo_s), float(hi_s)
        except ValueError:
            raise SpecError(f"--vary expects NAME=LO:HI, got {item!r}") from None
        if name in out:
            raise SpecError(f"--vary {name} given twice")
        out[name] = (lo, hi)
    return out


def vehicle_path_value(path: str, d: dict[str, Any] | None = None) -> float:
    """The number at dotted ``path`` of the vehicle parameter dict (default vehicle when ``d`` is None)."""
    from .. import params as _params

    node: Any = _params.default().to_dict() if d is None else d
    for part in path.split("."):
        try:
            node = node[int(part)] if isinstance(node, list) else node[part]
        except (KeyError, IndexError, ValueError, TypeError):
            raise SpecError(f"unknown --vary parameter {path!r} (named ones: {', '.join(NAMED_VARIABLES)}; "
                            "or a vehicle parameter path such as rotors.k_t, bodies.1.mass)") from None
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise SpecError(f"--vary {path}: not a number in the vehicle parameters")
    return float(node)


def set_vehicle_path(d: dict[str, Any], path: str, value: float) -> None:
    parts = path.split(".")
    node: Any = d
    for part in parts[:-1]:
        node = node[int(part)] if isinstance(node, list) else node[part]
    last = parts[-1]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value


def run_seed(seed: int, run: int) -> int:
    """The seed the run's simulators get (sensor noise, turbulence): from (seed, run) only."""
    import numpy as np

    return int(np.random.SeedSequence([seed, run]).generate_state(1, np.uint32)[0] & 0x7FFFFFFF)


def draw(spec: CampaignSpec, run: int) -> dict[str, float]:
    """Every randomization of run ``run``, as the flat name -> number columns of runs.csv.

    The default ones first (plant factors, pallet placement), then each swept
    quantity; the order of the draws is fixed, so adding a --vary name changes the
    draws after it but never the meaning of a column."""
    import numpy as np

    rng = np.random.default_rng(np.random.SeedSequence([spec.seed, run, 1]))
    nbodies = 3
    out: dict[str, float] = {}
    for b in range(nbodies):
        out[f"mass_factor_{b}"], out[f"inertia_factor_{b}"] = (float(x) for x in rng.uniform(1 - PERTURB, 1 + PERTURB, 2))
    out["k_t_factor"] = float(rng.uniform(1 - PERTURB, 1 + PERTURB))
    has_pallet = SCENARIOS[spec.scenario][0]
    if has_pallet:
        out["pallet_mass_factor"] = float(rng.uniform(1 - PERTURB, 1 + PERTURB))
        rad = PALLET_OFFSET * math.sqrt(rng.uniform())
        heading = rng.uniform(0.0, 2.0 * math.pi)
        yaw = rng.uniform(-0.5, 0.5)
        out["pallet_dx_m"], out["pallet_dy_m"] = rad * math.cos(heading), rad * math.sin(heading)
        if spec.sitl:  # the closed loop puts the pallet square to the axes; the firmware's mission is told its yaw
            out["pallet_yaw_rad"] = float(yaw)
    for name in sorted(spec.vary):
        lo, hi = spec.vary[name]
        value = float(rng.uniform(lo, hi))
        heading = float(rng.uniform(0.0, 2.0 * math.pi))   # used by wind / pallet_offset, drawn always
        if name == "pallet_offset":
            out["pallet_dx_m"], out["pallet_dy_m"] = value * math.cos(heading), value * math.sin(heading)
        if name == "wind":
            out["wind_heading_rad"] = heading
        out[name] = value
    if spec.perturb:
        from ..sim.perturb import Perturbations, draw_perturbations

        out.update(draw_perturbations(Perturbations.from_dict(spec.perturb), spec.seed, run))
    return out
