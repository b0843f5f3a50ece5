"""Which Lua commands a worker needs from the embedded Redis (issue 7): EVALSHA and SCRIPT, not EVAL."""

from __future__ import annotations

import os
import secrets
import shutil
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import redis

import app.broker as broker
from app.broker import EmbeddedRedis, broker_client
from app.cli.processes import start_child, stop_child
from app.processing.queue import use_broker
from tests.e2e.conftest import ROOT, WORKER_COMMAND
from tests.e2e.helpers import qar_file, upload, wait_for_flight


@pytest.fixture
def embedded_redis(reconfigure) -> Iterator[Callable[[], EmbeddedRedis]]:
    """``embedded_redis()`` starts an embedded server (as ``gearlife serve`` configures it) that the API in
    this process and the workers started afterwards use as their broker."""
    started: list[tuple[EmbeddedRedis, Path]] = []

    def start() -> EmbeddedRedis:
        directory = Path(f"/tmp/gl-lua-{secrets.token_hex(4)}")  # a short socket path
        server = EmbeddedRedis(directory / "redis.sock", persist=False).start()
        started.append((server, directory))
        reconfigure(redis_url=server.url)
        use_broker(server.url)
        return server

    yield start
    for server, directory in started:
        server.stop()
        shutil.rmtree(directory, ignore_errors=True)


def test_the_embedded_server_refuses_eval_and_runs_scripts_as_redis_py_sends_them(embedded_redis) -> None:
    client = broker_client(embedded_redis().url)
    with pytest.raises(redis.ResponseError, match="unknown command 'EVAL'"):
        client.eval("return 1", 0)
    with pytest.raises(redis.ResponseError, match="unknown command 'CONFIG'"):
        client.config_get("dir")
    assert client.register_script("return 7")() == 7  # EVALSHA, after SCRIPT LOAD on NOSCRIPT
    lock = client.lock("gl-test-lock", timeout=5)  # kombu's unacked-restore mutex
    assert lock.acquire(blocking=False)
    lock.release()


def test_a_worker_processes_through_the_embedded_server(client, tenant, embedded_redis, start_worker, tmp_path) -> None:
    embedded_redis()
    body = {"registration": "D-AGLA", "msn": "5012", "aircraft_type": "A320-214"}
    aircraft_id = client.post("/v1/aircraft", json=body, headers=tenant.headers).raise_for_status().json()["id"]
    start_worker()
    flight_id = upload(client, tenant, aircraft_id, qar_file(tmp_path)).json()["flight_id"]
    flight = wait_for_flight(client, tenant, flight_id)  # the worker's verdict: too few channels to observe
    assert flight["status"] == "failed" and flight["error"].startswith("required channel(s) not recorded")


def test_without_evalsha_a_worker_cannot_start(embedded_redis, settings, monkeypatch, tmp_path) -> None:
    """Why scripting stays on: kombu restores unacknowledged messages under a redis-py lock released by a Lua
    script, when the consumer connects. Should kombu stop needing it, this test fails: disable EVALSHA then."""
    monkeypatch.setattr(broker, "DISABLED_COMMANDS", (*broker.DISABLED_COMMANDS, "EVALSHA", "SCRIPT"))
    embedded_redis()
    log = tmp_path / "worker.log"
    with log.open("wb") as sink:
        worker = start_child(WORKER_COMMAND, env=os.environ, cwd=ROOT, stdout=sink, stderr=subprocess.STDOUT)
    try:
        assert worker.wait(timeout=60) == 1
    finally:
        stop_child(worker, timeout=10)
    output = log.read_text(errors="replace")
    assert "Unrecoverable error" in output and "unknown command 'EVALSHA'" in output and "unacked_mutex" in output
