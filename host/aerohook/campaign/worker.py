"""A campaign worker's one-time start-up, done once per process instead of inside its
first run: the scenario modules' imports, the generated MAVLink dialect (a ~1 MB
module: about 0.5 s of CPU to execute, a second more where no bytecode cache is
written), OpenCV and the cffi parse of the firmware library's declarations (the
Sitl's, the mission encoder's and each device model's). Measured per worker on the perturbed SITL pick-and-place:
about 0.9 s of CPU before the first run, against 1.2 s per run after it.

``warm_up()`` is the local pool's initializer, and ``import
aerohook.campaign.worker_preload`` runs it in the forkserver so every forked worker
inherits the warm state (copy-on-write) instead of redoing it;
``dask_plugin.WarmUpPlugin`` does the same on each Dask worker. None of it touches a firmware instance or any random
state, so a run's row does not depend on whether its worker was warm.
"""
from __future__ import annotations

__all__ = ["warm_up"]

_done = False


def warm_up() -> None:
    """Import and parse what every run needs; never raises (a broken install is the
    runs' own recorded failure, with its reason, not a dead worker)."""
    global _done
    if _done:
        return
    _done = True
    try:
        from ..fw import fwlib, mission
        from ..mavlink import dialect
        from ..sim import closed_loop, perturb, sitl, sitl_mission, sitl_scenarios  # noqa: F401
        from ..sim.devices import fast_baro, fast_chips, fast_esc, fast_qmc, fast_xh430
        from ..vision import pipeline  # noqa: F401  (OpenCV: the perturbed runs' pallet camera)
        from . import runner  # noqa: F401

        dialect.load()
        sitl._firmware_library(str(fwlib.library_path()))
        mission._lib()
        for mod in (fast_baro, fast_chips, fast_esc, fast_qmc, fast_xh430):
            fwlib.load(mod.CDEF, None)   # the key a device built with path=None looks up
    except Exception:  # noqa: BLE001 - see the docstring
        pass
