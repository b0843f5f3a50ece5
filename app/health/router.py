"""Liveness and readiness probes (no authentication)."""

from __future__ import annotations

import logging

from fastapi import APIRouter
from redis.backoff import NoBackoff
from redis.retry import Retry
from sqlalchemy import text

from app.broker import broker_client
from app.config import get_settings
from app.db import get_engine, get_sessionmaker
from app.problems import Problem, problem_responses
from app.processing.service import workers_seen

router = APIRouter(prefix="/health", tags=["health"])
log = logging.getLogger(__name__)


def database_reachable() -> bool:
    """True if the database answers ``SELECT 1``."""
    try:
        with get_engine().connect() as conn:
            conn.execute(text("SELECT 1"))
        return True
    except Exception:  # any driver error means "not ready"
        log.warning("readiness: database unreachable", exc_info=True)
        return False


def broker_reachable() -> bool:
    """True if the broker answers PING (one attempt: a probe must answer fast)."""
    with broker_client(get_settings().broker_url) as client:
        client.set_retry(Retry(NoBackoff(), 0))
        try:
            return bool(client.ping())
        except Exception:  # any client error means "not ready"
            log.warning("readiness: broker unreachable", exc_info=True)
            return False


def worker_consuming() -> dict[str, object]:
    """Whether a worker node reported itself consuming within ``worker_seen_timeout_s`` (informational)."""
    try:
        with get_sessionmaker()() as session:
            nodes = workers_seen(session, get_settings().worker_seen_timeout_s)
    except Exception:  # the database check reports the failure
        return {"consuming": False, "nodes": 0, "last_seen": None}
    last = max((n.seen_at for n in nodes), default=None)
    return {"consuming": bool(nodes), "nodes": len(nodes), "last_seen": last.isoformat() if last else None}


@router.head("/live", include_in_schema=False)
@router.get("/live")
async def live() -> dict[str, str]:
    """The process is up (GET or HEAD). A coroutine (no I/O): answered on the event loop, no thread hop."""
    return {"status": "ok"}


@router.head("/ready", include_in_schema=False)
@router.get("/ready", responses=problem_responses(503))
def ready() -> dict[str, object]:
    """Database and broker reachable (GET or HEAD); otherwise 503 problem JSON naming the failing check.

    ``worker`` reports whether a worker is consuming the queue (uploads are accepted without one:
    they wait queued), so a dashboard can tell processing has stopped.
    """
    checks = {"database": database_reachable(), "broker": broker_reachable()}
    if not all(checks.values()):
        failing = ", ".join(name for name, ok in checks.items() if not ok)
        raise Problem(
            503,
            "Service Unavailable",
            f"not reachable: {failing}",
            "not-ready",
            checks=checks,
            headers={"Retry-After": "5"},
        )
    return {"status": "ok", "checks": checks, "worker": worker_consuming()}
