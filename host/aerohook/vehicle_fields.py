"""The one mapping from the parameter file to the C core's vehicle struct.

``normalize(raw)`` turns the TOML layout of params.toml into the parameter dict
(``Params.to_dict()``); ``FIELDS`` says which ``ah_vehicle_t`` field (ah_params.h)
each entry of that dict fills; ``assignments(d)`` expands both into scalar
``(C field, value)`` pairs. ``Params.to_c()`` applies them to a cffi struct and
tools/gen_params_c.py writes them as the firmware's compiled-in defaults, so the
firmware, the simulator and the tests read one table. Standard library only: the
generator runs before anything is built.
"""
from __future__ import annotations

import copy

__all__ = ["FIELDS", "normalize", "assignments"]

# (ah_vehicle_t field, path in the parameter dict). "[]" in both: one entry per element
# of that list (bodies, DH rows); a list value fills the C array in row-major order.
FIELDS: tuple[tuple[str, str], ...] = (
    ("gravity", "gravity"),
    ("bodies[].mass", "bodies[].mass"),
    ("bodies[].com", "bodies[].com"),
    ("bodies[].inertia", "bodies[].inertia"),
    ("dh[].alpha", "dh[].alpha"),
    ("dh[].a", "dh[].a"),
    ("dh[].d", "dh[].d"),
    ("dh[].theta_offset", "dh[].theta_offset"),
    ("joint_min", "joints.min"),
    ("joint_max", "joints.max"),
    ("rotor_pos", "rotors.positions"),
    ("rotor_spin", "rotors.spin"),
    ("k_r", "rotors.k_r"),
    ("k_t", "rotors.k_t"),
    ("k_tau", "rotors.k_tau"),
    ("rotor_lag", "rotors.lag"),
    ("battery_nominal", "rotors.battery_nominal"),
    ("esc_pulse_min_us", "rotors.esc_pulse_min_us"),
    ("esc_pulse_max_us", "rotors.esc_pulse_max_us"),
    ("drag_linear", "drag.linear"),
    ("servo_km", "servo.k_m"),
    ("servo_iota", "servo.iota"),
    ("joint_viscous", "servo.viscous"),
    ("joint_coulomb", "servo.coulomb"),
    ("encoder_counts", "servo.encoder_counts"),
    ("camera_K", "camera.K"),
    ("camera_pos_B", "camera.position_B"),
    ("camera_q_BC", "camera.q_BC"),
    ("gyro_noise_density", "imu.gyro_noise_density"),
    ("accel_noise_density", "imu.accel_noise_density"),
    ("gyro_bias_walk", "imu.gyro_bias_walk"),
    ("accel_bias_walk", "imu.accel_bias_walk"),
)


def normalize(raw: dict) -> dict:
    """TOML layout -> the parameter dict (the arm's DH rows and joint limits move out
    of [arm]; every other section keeps its keys)."""
    arm = raw["arm"]
    d: dict = {
        "schema": raw.get("schema", 1),
        "gravity": float(raw["gravity"]),
        "bodies": [
            {"name": b["name"], "mass": float(b["mass"]), "com": [float(v) for v in b["com"]],
             "inertia": [[float(v) for v in row] for row in b["inertia"]]}
            for b in raw["bodies"]
        ],
        "dh": [{k: float(row[k]) for k in ("alpha", "a", "d", "theta_offset")} for row in arm["dh"]],
        "arm": {"l0": float(arm["l0"]), "l1": float(arm["l1"]), "l2": float(arm["l2"])},
        "joints": {"min": [float(v) for v in arm["joint_min"]], "max": [float(v) for v in arm["joint_max"]]},
        "rotors": {k: (copy.deepcopy(v) if isinstance(v, list) else v) for k, v in raw["rotors"].items()},
    }
    d["rotors"]["spin"] = [int(s) for s in d["rotors"]["spin"]]
    for key in ("drag", "servo", "camera", "imu"):
        d[key] = copy.deepcopy(raw[key])
    # simulated world (sim/world.py): optional, the vehicle does not need them
    for key in ("landing_gear", "pallet"):
        if key in raw:
            d[key] = copy.deepcopy(raw[key])
    # sensor calibration results (identify / calibrate commands), optional
    if "calibration" in raw:
        d["calibration"] = copy.deepcopy(raw["calibration"])
    # firmware tunables (MAVLink parameter protocol, tools/gen_param_table.py)
    if "tunable" in raw:
        d["tunable"] = copy.deepcopy(raw["tunable"])
    return d


def _get(d, path: str):
    for key in path.split("."):
        d = d[key]
    return d


def _flat(x) -> list[float]:
    if hasattr(x, "tolist"):  # a numpy array in a dict handed to Params.from_dict
        x = x.tolist()
    if isinstance(x, (list, tuple)):
        out: list[float] = []
        for v in x:
            out.extend(_flat(v))
        return out
    return [float(x)]


def assignments(d: dict) -> list[tuple[str, float]]:
    """Every scalar of ``ah_vehicle_t`` as ``("bodies[1].com[2]", value)``, from the
    parameter dict ``d``."""
    out: list[tuple[str, float]] = []
    for field, path in FIELDS:
        if "[]" in path:
            head, tail = path.split("[].", 1)
            rows = [(field.replace("[]", f"[{i}]", 1), _get(item, tail)) for i, item in enumerate(_get(d, head))]
        else:
            rows = [(field, _get(d, path))]
        for f, value in rows:
            vals = _flat(value)
            if not isinstance(value, (list, tuple)) and getattr(value, "ndim", 0) == 0:
                out.append((f, vals[0]))
            else:
                out.extend((f"{f}[{i}]", v) for i, v in enumerate(vals))
    return out
