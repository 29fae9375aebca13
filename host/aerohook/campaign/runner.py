"""One campaign run, start to record: what every engine's worker calls.

``run_one(spec, run)`` draws the run's randomization (spec.draw), builds the
perturbed plant, flies the scenario and returns the runs.csv row. It never raises:
an exception inside the flight is the run's failure, recorded with its reason, so
one bad run cannot take the campaign down.
"""
from __future__ import annotations

import math
import threading
import time
import traceback
from typing import Any

from .spec import NAMED_VARIABLES, CampaignSpec, draw, run_seed, set_vehicle_path

__all__ = ["run_one", "failed_row", "FIXED_COLUMNS", "WALL_COLUMN"]

FIXED_COLUMNS = ("run", "seed", "success", "reason", "place_error_m", "mission_s")
WALL_COLUMN = "run_wall_s"      # machine timing: the only column that differs between engines
PALLET_NOMINAL = (1.0, 0.0, 0.0)
HOVER_Z, HOVER_RMS_LIMIT = 1.0, 0.03   # the hover acceptance: position RMS under 3 cm
HOVER_SETTLE_S = 6.0                   # flown before the RMS window (a 15 % thrust deficit sags ~13 cm, ~2.5 s to recover)

# The firmware host library simulates its boards in one process-wide table and selects
# the board a call acts on (Sitl.use); its calls release the GIL. Two firmware-in-the-loop
# runs on two threads of one process (a Dask worker started with --nthreads 2, say) would
# step each other's board, so they take turns: more threads in one worker gain nothing, and the
# results stay those of any other engine (give Dask workers --nthreads 1).
_SITL_LOCK = threading.Lock()


def _plant(draws: dict[str, float], vary: dict[str, Any]):
    """The World's vehicle: the default one scaled by the run's factors, then the swept values."""
    import numpy as np

    from .. import params as _params

    d = _params.default().to_dict()
    if len(d["bodies"]) != 3:
        raise RuntimeError("the campaign's draws assume three bodies (base, link 1, link 2)")
    for b, body in enumerate(d["bodies"]):
        body["mass"] = float(body["mass"]) * draws[f"mass_factor_{b}"]
        body["inertia"] = (np.asarray(body["inertia"], float) * draws[f"inertia_factor_{b}"]).tolist()
    d["rotors"]["k_t"] = float(d["rotors"]["k_t"]) * draws["k_t_factor"]
    if "pallet_mass_factor" in draws:
        d["pallet"]["mass"] = float(d["pallet"]["mass"]) * draws["pallet_mass_factor"]
    if "payload_mass" in vary:
        d["pallet"]["mass"] = draws["payload_mass"]
    for name in vary:
        if name not in NAMED_VARIABLES:
            set_vehicle_path(d, name, draws[name])
    return _params.Params.from_dict(d)


def _wind(draws: dict[str, float]):
    from ..sim.world import Wind

    if "wind" not in draws:
        return None
    v, h = draws["wind"], draws["wind_heading_rad"]
    return Wind(mean_W=(v * math.cos(h), v * math.sin(h), 0.0))


def _scale_noise(sim, k: float) -> None:
    """Every noise term of the sensor models (ah_sim_t) times ``k``."""
    sim.imu.gyro_noise_density *= k
    sim.imu.accel_noise_density *= k
    sim.imu.gyro_bias_walk *= k
    sim.imu.accel_bias_walk *= k
    sim.enc.rate_sigma *= k
    sim.baro.sigma *= k
    sim.mag.sigma *= k
    sim.cam.pos_sigma *= k
    sim.cam.att_sigma *= k


def _pick_and_place(spec: CampaignSpec, seed: int, draws: dict[str, float]) -> tuple[bool, str, float, float]:
    plant = _plant(draws, spec.vary)
    pallet = (PALLET_NOMINAL[0] + draws["pallet_dx_m"], PALLET_NOMINAL[1] + draws["pallet_dy_m"], PALLET_NOMINAL[2])
    wind = _wind(draws)
    noise = draws.get("sensor_noise")
    if spec.sitl:
        from ..sim.sitl import SitlConfig
        from ..sim.sitl_mission import MissionPlan, run as run_mission
        from ..sim.sitl_scenarios import mission_cause
        from ..sim.world import Wind

        cfg = SitlConfig(seed=seed, plant_params=plant, wind=wind or Wind())
        if noise is not None:
            cfg.camera_pos_sigma *= noise
            cfg.camera_att_sigma *= noise
            cfg.gyro_sigma *= noise
            cfg.accel_sigma *= noise
        plan = MissionPlan(pallet=pallet, pallet_yaw=draws["pallet_yaw_rad"])
        on_step = None
        if spec.perturb:
            from ..sim.perturb import apply as apply_perturbations

            on_step = apply_perturbations(draws, cfg, plan, seed)
        with _SITL_LOCK:
            res = run_mission(plan, cfg, on_step=on_step)
        reason = "" if res["success"] else mission_cause(res)
        return bool(res["success"]), reason, float(res["place_error_m"]), float(res["duration_s"])
    from ..sim.closed_loop import run_mission

    def setup(loop) -> None:
        if noise is not None:
            _scale_noise(loop.sensors.c, noise)

    r = run_mission(seed, perturb=0.0, plant_params=plant, pallet_pos=pallet, pallet_nominal=PALLET_NOMINAL,
                    wind=wind, estimator=noise is not None, on_loop=setup)
    return bool(r.success), r.cause, float(r.place_error), float(r.duration)


def _hover(spec: CampaignSpec, seed: int, draws: dict[str, float]) -> tuple[bool, str, float, float]:
    import numpy as np

    from ..sim.closed_loop import ClosedLoop

    noise = draws.get("sensor_noise")
    loop = ClosedLoop(_plant(draws, spec.vary), seed=seed, pallet_pos=None, wind=_wind(draws),
                      estimator=noise is not None)
    if noise is not None:
        _scale_noise(loop.sensors.c, noise)
    target = np.array([0.0, 0.0, HOVER_Z])
    loop.hover(target)
    r = loop.run(HOVER_SETTLE_S + spec.hover_s, lambda t, lp: (target, 0.0, (0.0, 0.0)))
    if r.error:
        return False, f"crash: {r.error}", math.nan, float(spec.hover_s)
    held = r.t >= HOVER_SETTLE_S   # the integrators take up the plant's perturbation first
    rms = float(np.sqrt(np.mean(np.sum((r.xi[held, :3] - target) ** 2, axis=1))))
    ok = rms < HOVER_RMS_LIMIT
    return ok, "" if ok else f"position rms {rms * 100:.1f} cm > {HOVER_RMS_LIMIT * 100:.0f} cm", math.nan, \
        float(spec.hover_s)


_RUNNERS = {"pick_and_place": _pick_and_place, "hover": _hover}


def run_one(spec: CampaignSpec | dict[str, Any], run: int) -> dict[str, Any]:
    """Fly run ``run`` of the campaign; the runs.csv row (never raises for a failed flight)."""
    if isinstance(spec, dict):
        spec = CampaignSpec(**spec)
    seed = run_seed(spec.seed, run)
    draws = draw(spec, run)
    t0 = time.perf_counter()
    try:
        ok, reason, err, mission_s = _RUNNERS[spec.scenario](spec, seed, draws)
    except Exception as exc:  # noqa: BLE001 - the run's failure, recorded with its reason
        last = traceback.extract_tb(exc.__traceback__)[-1]
        ok, err, mission_s = False, math.nan, math.nan
        reason = f"error: {type(exc).__name__}: {exc} ({last.filename.rsplit('/', 1)[-1]}:{last.lineno})"
    row: dict[str, Any] = {"run": run, "seed": seed, "success": ok, "reason": " ".join(reason.split()),
                           "place_error_m": err, "mission_s": mission_s}
    row.update(draws)
    row[WALL_COLUMN] = time.perf_counter() - t0
    return row


def failed_row(spec: CampaignSpec | dict[str, Any], run: int, reason: str) -> dict[str, Any]:
    """The row of a run the engine gave up on (its worker died on every attempt)."""
    if isinstance(spec, dict):
        spec = CampaignSpec(**spec)
    row: dict[str, Any] = {"run": run, "seed": run_seed(spec.seed, run), "success": False, "reason": reason,
                           "place_error_m": math.nan, "mission_s": math.nan}
    row.update(draw(spec, run))
    row[WALL_COLUMN] = math.nan
    return row
