"""The server process moves its start-up objects out of the cycle collector's reach; apps made in a test process
do not (their objects would never be collected)."""

from __future__ import annotations

import subprocess
import sys

import pytest

PROBE = """
import gc, sys
from fastapi.testclient import TestClient
from app.main import create_app
freeze = sys.argv[1] == "on"
with TestClient(create_app(freeze_startup_objects=freeze)) as client:
    assert client.get("/health/live").status_code == 200
    print(gc.get_freeze_count())
"""


@pytest.mark.parametrize(("setting", "frozen"), [("on", True), ("off", False)])
def test_start_up_freezes_the_objects_alive_then_only_when_asked(settings, setting, frozen):
    result = subprocess.run(
        [sys.executable, "-c", PROBE, setting], capture_output=True, text=True, timeout=120, check=True
    )
    count = int(result.stdout.split()[-1])
    assert (count > 10_000) is frozen, count  # the modules, the app and the model tables: ~200,000 objects


def test_the_served_app_freezes_and_a_made_one_does_not():
    from app.main import app, create_app

    assert app.state.freeze_startup_objects is True
    assert create_app().state.freeze_startup_objects is False
