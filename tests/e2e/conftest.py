"""End-to-end fixtures: a real Celery worker process on the test database and broker."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from app.cli.processes import start_child, stop_child
from app.config import Settings
from app.processing.queue import use_broker

ROOT = Path(__file__).resolve().parents[2]
WORKER_READY_TIMEOUT_S = 60.0
WORKER_COMMAND = [
    sys.executable,
    "-m",
    "celery",
    "-A",
    "worker.celery_app",
    "worker",
    "--pool=solo",
    "--loglevel=INFO",
    "--without-mingle",
    "--without-gossip",
    "--without-heartbeat",
]


@dataclass
class WorkerProcess:
    """A ``celery -A worker.celery_app worker --pool solo`` child and its log file."""

    process: subprocess.Popen[bytes]
    log: Path
    killed: bool = False

    def kill(self) -> None:
        """SIGKILL the worker (a crash: no shutdown, its task unacknowledged) and reap it."""
        os.kill(self.process.pid, signal.SIGKILL)
        self.process.wait(timeout=10)
        self.killed = True

    def output(self) -> str:
        return self.log.read_text(errors="replace")

    def wait_for_log(self, text: str, count: int = 1, timeout: float = 30.0) -> None:
        """Block until ``text`` occurs ``count`` times in the worker's log."""
        deadline = time.monotonic() + timeout
        while self.output().count(text) < count:
            assert self.process.poll() is None, f"worker exited with {self.process.returncode}:\n{self.output()}"
            assert time.monotonic() < deadline, f"{text!r} x{count} not logged within {timeout} s:\n{self.output()}"
            time.sleep(0.1)


@pytest.fixture(autouse=True)
def dispatch_to_test_broker(settings: Settings) -> Iterator[None]:
    """The API in this process publishes to the test broker."""
    use_broker(settings.broker_url)
    yield
    use_broker(settings.broker_url)


@pytest.fixture
def start_worker(settings: Settings, tmp_path: Path, compiled_kernels: None) -> Iterator[Callable[[], WorkerProcess]]:
    """``start_worker()`` runs a worker with this test's configuration and waits until it is ready."""
    started: list[WorkerProcess] = []

    def start() -> WorkerProcess:
        log = tmp_path / f"worker-{len(started)}.log"
        with log.open("wb") as sink:
            process = start_child(
                WORKER_COMMAND,
                env=os.environ,
                cwd=ROOT,
                stdout=sink,
                stderr=subprocess.STDOUT,
            )
        worker = WorkerProcess(process, log)
        started.append(worker)
        worker.wait_for_log(" ready.", timeout=WORKER_READY_TIMEOUT_S)
        return worker

    yield start
    for worker in started:
        if not worker.killed:
            assert stop_child(worker.process, timeout=20) == 0, worker.output()


@pytest.fixture
def worker_process(start_worker: Callable[[], WorkerProcess]) -> WorkerProcess:
    """A running worker, stopped after the test."""
    return start_worker()
