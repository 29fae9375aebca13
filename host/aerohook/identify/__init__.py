"""Calibration and identification of the vehicle (thesis ch. 4).

One module per job: ``rotor`` (thrust-stand fits, eq 3.24 / 3.27), ``servo`` (torque
constant and deadband, eq 3.39 / 4.4-4.5), ``inertia`` (CAD parts -> body, eq
4.1-4.3), ``imu`` (biases and noise at rest, eq 4.6-4.7, Allan deviation), ``mag``
(hard- and soft-iron ellipsoid fit), ``csv_input`` / ``tlog_input`` (reading the
measurements), ``vehicle_overlay`` (the identified values as a vehicle overlay TOML)
and ``plots`` (the figures of thesis ch. 4).

Importing this package is cheap: numpy and the rest are imported by the modules.
"""
from __future__ import annotations

__all__ = ["InputError"]


class InputError(ValueError):
    """Bad user input (missing columns, mixed units, too few points, not at rest, ...).

    The CLI prints it as one line and exits with status 2, writing nothing."""
