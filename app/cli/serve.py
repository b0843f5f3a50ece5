"""``gearlife serve``: embedded Redis, a Celery worker and the API as supervised child processes.

A child that dies is restarted with exponential backoff (the API stays up while the worker is
restarted, and the other way round). SIGINT or SIGTERM — also when the process was started in the
background with SIGINT ignored — stops everything in reverse start order; children are in their
own session, die with the supervisor, and each one's whole process group is killed after it
stopped, so nothing is orphaned. With ``demo`` the demo fleet is loaded once the API is ready; if
that fails, everything is stopped and the exit status is 1.
"""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from contextlib import ExitStack

import httpx

from app.broker import EmbeddedRedis
from app.cli.processes import start_child, stop_child
from app.config import Settings
from app.db import upgrade_database
from app.observability.metrics import prepare_multiprocess_dir

log = logging.getLogger(__name__)

POLL_INTERVAL_S = 0.2
#: restart backoff: first delay, doubled after each crash up to the maximum, reset once a child ran this long
BACKOFF_INITIAL_S = 1.0
BACKOFF_MAX_S = 30.0
STABLE_AFTER_S = 60.0
READY_TIMEOUT_S = 120.0


def worker_command(queue: str = "primary") -> list[str]:
    """The ``gearlife worker`` command line for ``queue`` (``primary`` or ``bands``), run with this interpreter."""
    return [sys.executable, "-m", "app.cli.main", "worker", "--queue", queue]


def api_command(host: str, port: int, workers: int) -> list[str]:
    """The uvicorn command line serving ``app.main:app`` with ``workers`` processes."""
    return [
        sys.executable,
        "-m",
        "uvicorn",
        "app.main:app",
        "--host",
        host,
        "--port",
        str(port),
        "--workers",
        str(workers),
        "--no-access-log",
    ]


class StopRequest:
    """Signal handler recording that a stop was asked for.

    A plain attribute on purpose: a handler runs between two bytecodes of the main thread, so
    one that takes a lock (``threading.Event.set``) deadlocks when it interrupts code holding
    that lock — e.g. a second Ctrl-C arriving while the first handler runs.
    """

    def __init__(self) -> None:
        self.signum: int | None = None

    def __call__(self, signum: int, _frame: object) -> None:
        self.signum = signum


class Supervised:
    """One child kept running: started by ``start``, restarted with exponential backoff when it exits
    (``start`` returns None for a server found already answering, which is not ours to watch)."""

    def __init__(self, name: str, start: Callable[[], subprocess.Popen[bytes] | None]) -> None:
        self.name = name
        self._start = start
        self.process: subprocess.Popen[bytes] | None = None
        self.started_at = 0.0
        self.backoff = BACKOFF_INITIAL_S
        self.restart_at: float | None = None
        self.restarts = 0

    def start(self) -> None:
        self.process = self._start()
        self.started_at = time.monotonic()
        self.restart_at = None

    def check(self, now: float) -> None:
        """Notice an exit (schedule the restart) or a due restart (start again)."""
        if self.restart_at is not None:
            if now >= self.restart_at:
                log.info("restarting %s (restart %d)", self.name, self.restarts + 1)
                self.restarts += 1
                self.start()
            return
        if self.process is None or self.process.poll() is None:
            if now - self.started_at >= STABLE_AFTER_S:
                self.backoff = BACKOFF_INITIAL_S
            return
        log.error("%s exited with code %s; restarting in %.0f s", self.name, self.process.returncode, self.backoff)
        kill_group(self.process)
        self.restart_at = now + self.backoff
        self.backoff = min(2 * self.backoff, BACKOFF_MAX_S)

    def stop(self, timeout: float = 30.0) -> None:
        if self.process is not None:
            stop_child(self.process, timeout)
            kill_group(self.process)


def kill_group(process: subprocess.Popen[bytes]) -> None:
    """SIGKILL whatever is left of a stopped child's process group (e.g. a crashed worker's pool processes)."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def wait_ready(url: str, stop: StopRequest, timeout: float = READY_TIMEOUT_S) -> bool:
    """Poll ``url`` until it answers 200 (True), a stop is requested or ``timeout`` passes (False)."""
    deadline = time.monotonic() + timeout
    while stop.signum is None and time.monotonic() < deadline:
        try:
            if httpx.get(url, timeout=2).status_code == 200:
                return True
        except httpx.HTTPError:
            pass
        time.sleep(0.5)
    return False


class DemoLoad(threading.Thread):
    """Load the demo fleet in the background once the API is ready; ``error`` says why it failed."""

    def __init__(self, settings: Settings, base_url: str, stop: StopRequest) -> None:
        super().__init__(name="demo", daemon=True)
        self.settings, self.base_url, self.stop = settings, base_url, stop
        self.error: str | None = None

    def run(self) -> None:
        from app.cli.demo import print_banner, run_demo

        try:
            if not wait_ready(f"{self.base_url}/health/ready", self.stop):
                self.error = f"the API at {self.base_url} did not become ready"
                return
            run_demo(self.settings, self.base_url)
            print_banner(self.settings, self.base_url)
        except Exception as exc:  # any failure of the demo load stops the service (reported, not raised)
            log.exception("demo load failed")
            self.error = f"demo load failed: {exc}"


def serve(settings: Settings, host: str, port: int, demo: bool = False) -> int:
    """Migrate, start Redis (if embedded), worker and API, supervise them; returns the exit status."""
    stop = StopRequest()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, stop)  # also overrides a SIG_IGN inherited from a backgrounding shell
    upgrade_database(settings.resolved_database_url)
    children: list[Supervised] = []
    prepare_multiprocess_dir(settings.data_dir / "metrics")  # API and worker processes add up on /metrics
    with ExitStack() as stack:
        if settings.uses_embedded_redis:
            redis = EmbeddedRedis(
                settings.embedded_redis_socket,
                password_file=settings.embedded_redis_password_file,
                data_dir=settings.embedded_redis_dir,
                executable=settings.redis_server,
            )
            children.append(Supervised("embedded Redis", lambda: redis.start().process))
            log.info("embedded Redis on %s", settings.embedded_redis_socket)
        children.append(Supervised("worker", lambda: start_child(worker_command())))
        if settings.uncertainty_samples:  # Monte Carlo bands: their own low-priority worker
            children.append(Supervised("band worker", lambda: start_child(worker_command("bands"))))
        children.append(Supervised("api", lambda: start_child(api_command(host, port, settings.api_workers))))
        for supervised in children:
            supervised.start()
            stack.callback(supervised.stop)
        log.info("API on http://%s:%d (docs at /docs, %d processes); Ctrl-C stops", host, port, settings.api_workers)
        loader = DemoLoad(settings, f"http://{host}:{port}", stop) if demo else None
        if loader:
            loader.start()
        status = 0
        while stop.signum is None:
            now = time.monotonic()
            for supervised in children:
                supervised.check(now)
            if loader and not loader.is_alive() and loader.error:
                log.error("%s; stopping", loader.error)
                status = 1
                break
            time.sleep(POLL_INTERVAL_S)
        log.info("stopping API, worker%s", ", embedded Redis" if settings.uses_embedded_redis else "")
    return status
