"""A failed test in this folder shows the end of the log of every flying SITL that ran
during it (a crash, a traceback, the simulator's last lines), also for a simulator a
module fixture shares."""
from __future__ import annotations

import pytest

from flying_sitl import RUN


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    if not rep.failed:
        return
    for sim in RUN:
        if sim.stopped is None or sim.stopped >= call.start:
            rep.sections.append((f"flying SITL log ({rep.when})", sim.log_tail()))
