"""CLI commands load only what they use: no command but a simulating one imports Pinocchio (or numba)."""

from __future__ import annotations

import subprocess
import sys

import pytest

PROBE = """
import json, resource, sys
from typer.testing import CliRunner
from app.cli.main import cli
result = CliRunner().invoke(cli, sys.argv[1:])
loaded = [m for m in ("pinocchio", "numba", "scipy", "h5py", "numpy", "celery") if m in sys.modules]
rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"exit": result.exit_code, "loaded": loaded, "rss_mb": rss_mb}))
"""


def run_cli(*args: str) -> dict:
    import json

    out = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True, check=True, timeout=120)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    "args",
    [
        ("--help",),
        ("synth", "--help"),
        ("migrate", "--help"),
        ("admin", "create-key", "--help"),
        ("worker", "--help"),
        ("demo", "--help"),
    ],
)
def test_help_of_every_command_loads_no_engineering_model(args: tuple[str, ...]) -> None:
    probe = run_cli(*args)
    assert probe["exit"] == 0
    assert not {"pinocchio", "numba", "h5py"} & set(probe["loaded"]), probe


def test_upload_loads_neither_the_models_nor_numpy(tmp_path) -> None:
    probe = run_cli(
        "upload", str(tmp_path), "--aircraft", "X", "--api-key", "k", "--url", "http://127.0.0.1:9", "--retries", "0"
    )
    assert probe["exit"] == 2  # nothing listens there: stops before any file
    assert probe["loaded"] == [], probe
