"""Set-up shared by the vision tests that fly the firmware: the firmware host library built
(once per session, through the root conftest's make_target)."""
from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def fwlib(make_target):
    make_target("fwlib")
