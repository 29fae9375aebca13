"""The Dask worker plugin of the campaign engine (imported only once ``distributed`` is
known to be installed): each worker does its one-time start-up (``worker.warm_up``)
as it joins the campaign, so its first run is a run like the others."""
from __future__ import annotations

from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin

from .worker import warm_up

__all__ = ["WarmUpPlugin"]


class WarmUpPlugin(WorkerPlugin):
    name = "aerohook-campaign-warm-up"

    def setup(self, worker: Any) -> None:
        warm_up()
