"""The FastAPI application: ``create_app()`` factory and the module-level ``app`` (``uvicorn app.main:app``)."""

from __future__ import annotations

import asyncio
import gc
import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

import sqlalchemy.exc
from fastapi import FastAPI, Request, Response
from starlette.concurrency import run_in_threadpool

from app.auth.gate import RequestGate
from app.auth.router import router as auth_router
from app.config import get_settings
from app.dashboard.router import install_dashboard
from app.docs import install_docs
from app.fatigue.router import router as fatigue_router
from app.fleet.router import router as fleet_router
from app.flights.router import UPLOAD_PATH
from app.flights.router import router as flights_router
from app.flights.service import staging_dir, sweep_stale_uploads
from app.health.router import router as health_router
from app.mappings.router import router as mappings_router
from app.observability.logs import configure_logging
from app.observability.metrics import RequestObservability
from app.observability.router import router as metrics_router
from app.problems import install_problem_handlers, problem_response
from app.processing.engine import current_versions
from app.processing.router import router as processing_router
from app.read_cache import ReadCache
from app.throttle import close_clients

SWEEP_INTERVAL_S = 600.0

log = logging.getLogger(__name__)


async def sweep_partial_uploads() -> None:
    """Every ``SWEEP_INTERVAL_S``, from start-up on: delete partial uploads left by a dead process
    (not written for ten idle timeouts, at least ten minutes)."""
    while True:
        settings = get_settings()
        try:
            staging = staging_dir(settings.resolved_storage_dir)
            await run_in_threadpool(sweep_stale_uploads, staging, max(600.0, 10 * settings.body_idle_timeout_s))
        except OSError:
            log.warning("sweep of partial uploads failed", exc_info=True)
        await asyncio.sleep(SWEEP_INTERVAL_S)


def freeze_startup_objects() -> None:
    """Move every object alive now (modules, the app, the model version's tables: ~200,000 objects, kept for the
    process's life) out of the cycle collector's reach (:func:`gc.freeze`). A full collection then scans only
    what requests made since: here 180 ms -> under 1 ms, a pause every request in flight waited through."""
    gc.collect()
    gc.freeze()


@asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[None]:
    sweeper = asyncio.create_task(sweep_partial_uploads())
    # every fatigue read names the model version in force, which takes seconds to work out (the aircraft
    # definition, the fatigue model's digest) once per process: before the first request, not during it
    await run_in_threadpool(current_versions)
    if app.state.freeze_startup_objects:
        freeze_startup_objects()
    yield
    sweeper.cancel()
    await close_clients()


async def database_busy(request: Request, exc: Exception) -> Response:
    """503 problem (with ``Retry-After``) when no pooled connection came free in time or the database is
    unreachable or busy: the client may retry; nothing internal is shown to it. The log keeps the cause (a
    SQLite "no such table" of a database never migrated is an OperationalError too)."""
    log.warning("database busy or unreachable on %s %s", request.method, request.url.path, exc_info=exc)
    return problem_response(
        503,
        "Service Unavailable",
        "the database is busy or unreachable; retry shortly",
        "database-unavailable",
        instance=request.url.path,
        headers={"Retry-After": "2"},
    )


def create_app(freeze_startup_objects: bool = False) -> FastAPI:
    """A new application with every router and the RFC 9457 error handlers; ``freeze_startup_objects``: the server
    process's (:func:`freeze_startup_objects` at start-up; off for apps made in a test process, whose objects
    would stay uncollected)."""
    app = FastAPI(
        title="gearlife",
        version="0.1.0",
        summary="Landing-gear fatigue monitoring from recorded flight data.",
        docs_url=None,
        redoc_url=None,
        lifespan=lifespan,
        redirect_slashes=False,  # Starlette's slash redirect would take its Location from the client's Host
    )
    app.state.freeze_startup_objects = freeze_startup_objects
    install_problem_handlers(app)
    app.add_exception_handler(sqlalchemy.exc.TimeoutError, database_busy)
    app.add_exception_handler(sqlalchemy.exc.OperationalError, database_busy)
    app.add_middleware(ReadCache)  # inside the gate: the key and rate limit are checked first
    app.add_middleware(RequestGate, streaming_paths=UPLOAD_PATH)
    app.add_middleware(RequestObservability)  # outermost: sees every answer, the gate's too
    # a request is matched against the routes in this order (each costs a few microseconds), so the most read come
    # first: health probes, then the dashboards' fatigue and fleet views
    app.include_router(health_router)
    app.include_router(fatigue_router)
    app.include_router(fleet_router)
    app.include_router(flights_router)
    app.include_router(processing_router)
    app.include_router(mappings_router)
    app.include_router(auth_router)
    app.include_router(metrics_router)
    install_dashboard(app)
    install_docs(app)
    return app


configure_logging(get_settings().log_format)  # the server process's logging (uvicorn app.main:app)
app = create_app(freeze_startup_objects=True)
