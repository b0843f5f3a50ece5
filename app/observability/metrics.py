"""Prometheus metrics: HTTP requests and latency, task durations and outcomes, queue depth, processing lag.

Counters and histograms are recorded where the work happens (API processes, worker processes).
With several processes (uvicorn ``--workers``, Celery prefork, ``gearlife serve``) set
``PROMETHEUS_MULTIPROC_DIR`` to a directory they all share, emptied before they start (``gearlife
serve`` does this under ``<data_dir>/metrics``): ``GET /metrics`` then adds up every process's
values. The backlog (jobs by status, broker queue length, age of the oldest unprocessed upload) is
read from the database and broker at scrape time, so every API replica reports the same figures.
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import time
import uuid
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path

from prometheus_client import CONTENT_TYPE_LATEST, REGISTRY, CollectorRegistry, Counter, Histogram, generate_latest
from prometheus_client.core import GaugeMetricFamily, Metric
from prometheus_client.multiprocess import MultiProcessCollector
from starlette.datastructures import MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.observability import context

log = logging.getLogger("gearlife.access")

MULTIPROC_ENV = "PROMETHEUS_MULTIPROC_DIR"
REQUEST_ID_HEADER = "X-Request-ID"
_CLIENT_REQUEST_ID = re.compile(r"[A-Za-z0-9._:-]{1,64}")

HTTP_REQUESTS = Counter(
    "gearlife_http_requests_total",
    "HTTP requests answered, by route template and status.",
    ["method", "route", "status"],
)
HTTP_REQUEST_SECONDS = Histogram(
    "gearlife_http_request_duration_seconds", "Time to answer an HTTP request, s.", ["method", "route"]
)
TASKS = Counter("gearlife_tasks_total", "Celery tasks finished, by outcome (Celery state).", ["task", "state"])
TASK_SECONDS = Histogram(
    "gearlife_task_duration_seconds",
    "Run time of a Celery task, s.",
    ["task"],
    buckets=(0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 120, 300, 900),
)


def prepare_multiprocess_dir(directory: Path) -> None:
    """Use (and empty) ``directory`` for multi-process metrics unless ``PROMETHEUS_MULTIPROC_DIR`` is set;
    call before starting the processes that record metrics (they inherit the environment)."""
    if os.environ.get(MULTIPROC_ENV):
        return
    shutil.rmtree(directory, ignore_errors=True)
    directory.mkdir(parents=True)
    os.environ[MULTIPROC_ENV] = str(directory.resolve())


class BacklogCollector:
    """Jobs by status, broker queue length and processing lag, read when scraped."""

    def collect(self) -> Iterator[Metric]:
        from sqlalchemy import func, select

        from app.db import get_sessionmaker
        from app.tables import Flight, ProcessingJob
        from app.vocabulary import FlightStatus

        jobs = GaugeMetricFamily(
            "gearlife_processing_jobs",
            "Processing jobs by kind (process_flight, recompute_fatigue, uncertainty_band) and status.",
            labels=["kind", "status"],
        )
        lag = GaugeMetricFamily(
            "gearlife_processing_lag_seconds", "Age of the oldest upload not yet processed (0 when none), s."
        )
        try:
            with get_sessionmaker()() as session:
                by_kind_status = session.execute(
                    select(ProcessingJob.kind, ProcessingJob.status, func.count()).group_by(
                        ProcessingJob.kind, ProcessingJob.status
                    )
                ).all()
                oldest = session.scalar(
                    select(func.min(Flight.created_at)).where(
                        Flight.status.in_((FlightStatus.RECEIVED, FlightStatus.PROCESSING))
                    )
                )
        except Exception:  # noqa: BLE001 - a scrape must answer even when the database is down
            log.warning("metrics: database not readable", exc_info=True)
            return
        for kind, status, count in sorted(by_kind_status):
            jobs.add_metric([kind, status], count)
        if oldest is not None and oldest.tzinfo is None:
            oldest = oldest.replace(tzinfo=UTC)
        lag.add_metric([], (datetime.now(UTC) - oldest).total_seconds() if oldest else 0.0)
        yield jobs
        yield lag
        queued = self._broker_queue_lengths()
        if queued is not None:
            length = GaugeMetricFamily(
                "gearlife_broker_queue_length", "Task messages waiting in a broker queue.", labels=["queue"]
            )
            for queue, count in queued.items():
                length.add_metric([queue], count)
            yield length

    @staticmethod
    def _broker_queue_lengths() -> dict[str, int] | None:
        """Messages waiting per queue (flights, then the low-priority band queue); None if the broker is down."""
        from app.broker import broker_client
        from app.config import get_settings
        from app.processing.task_names import BAND_QUEUE, PRIMARY_QUEUE

        try:
            client = broker_client(get_settings().broker_url)
            return {queue: int(client.llen(queue)) for queue in (PRIMARY_QUEUE, BAND_QUEUE)}
        except Exception:  # noqa: BLE001 - broker down: the figure is left out
            return None


class _ThisProcess:
    """This process's own metrics (single-process mode)."""

    def collect(self) -> Iterator[Metric]:
        yield from REGISTRY.collect()


def scrape_registry(backlog: bool = True) -> CollectorRegistry:
    """The registry to expose: every process's values in multi-process mode, else this process's;
    with the backlog figures unless ``backlog`` is False."""
    registry = CollectorRegistry(auto_describe=False)
    if os.environ.get(MULTIPROC_ENV):
        MultiProcessCollector(registry)
    else:
        registry.register(_ThisProcess())
    if backlog:
        registry.register(BacklogCollector())
    return registry


def metrics_response() -> tuple[bytes, str]:
    """The exposition text of :func:`scrape_registry` and its content type."""
    return generate_latest(scrape_registry()), CONTENT_TYPE_LATEST


class RequestObservability:
    """ASGI middleware: a request id (the client's ``X-Request-ID`` if well formed, else a new one) in
    the logs' context and the response header; request count and latency by route template."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        offered = dict(scope.get("headers") or []).get(b"x-request-id", b"").decode("latin-1")
        request_id = offered if _CLIENT_REQUEST_ID.fullmatch(offered) else uuid.uuid4().hex
        token = context.request_id.set(request_id)
        status = 500

        async def send_with_id(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
                MutableHeaders(scope=message).append(REQUEST_ID_HEADER, request_id)
            await send(message)

        started = time.perf_counter()
        try:
            await self.app(scope, receive, send_with_id)
        finally:
            seconds = time.perf_counter() - started
            route = getattr(scope.get("route"), "path", None) or "unmatched"
            method = scope["method"]
            HTTP_REQUESTS.labels(method, route, str(status)).inc()
            HTTP_REQUEST_SECONDS.labels(method, route).observe(seconds)
            log.info(
                "%s %s %d",
                method,
                scope["path"],
                status,
                extra={"route": route, "status": status, "duration_ms": round(seconds * 1000, 2)},
            )
            context.request_id.reset(token)
