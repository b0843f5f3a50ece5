"""Processing-job lifecycle in the database: claim, heartbeat, then succeed or fail — exactly once.

A job is *claimed* by an atomic ``UPDATE ... WHERE`` that moves it to ``running`` and increments
``attempts``; the new attempt number is the claim's fencing token. While the job runs, a
heartbeat thread refreshes ``heartbeat_at`` under that token; a running job whose heartbeat is
older than ``heartbeat_timeout_s`` is abandoned (its worker died) and may be claimed again.
Outputs are written in one transaction together with ``succeeded``/``failed``, and only if the
job still carries the token, so a duplicated, late or retried delivery never applies twice.

Every task follows the same steps (:class:`JobSteps`): ``load`` its inputs once claimed,
``compute`` outside any transaction (pure ``models`` code), then ``record`` the outputs (or
``record_failure``) in the transaction that closes the job. Tasks that add rows elsewhere
(damage per component and landing) back the fencing with their tables' unique constraints.
"""

from __future__ import annotations

import logging
import threading
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime, timedelta
from typing import Any, Generic, Literal, TypeVar

from sqlalchemy import ColumnElement, and_, func, or_, update
from sqlalchemy.exc import DBAPIError, DisconnectionError, OperationalError
from sqlalchemy.orm import Session, sessionmaker

import app.tables  # noqa: F401  (complete metadata for foreign keys)
from app.config import get_settings
from app.db import rows_matched, utcnow
from app.processing.tables import ProcessingJob

log = logging.getLogger(__name__)

In = TypeVar("In")  # inputs loaded from the database
R = TypeVar("R")  # result of the pure computation

Outcome = Literal["succeeded", "failed", "skipped"]


@dataclass(frozen=True)
class Claim:
    """A job held by this delivery: ``attempt`` is the fencing token."""

    job_id: int
    flight_id: int | None
    component_id: int | None
    operator_id: int | None
    attempt: int


@dataclass(frozen=True)
class JobSteps(Generic[In, R]):
    """What a job kind does; ``summarise`` gives the JSON kept in ``processing_jobs.result``."""

    kind: str
    load: Callable[[Session, Claim], In]
    compute: Callable[[In], R]
    record: Callable[[Session, Claim, R], None]
    record_failure: Callable[[Session, Claim, str], None]
    summarise: Callable[[R], dict[str, Any]]


def is_transient(exc: BaseException) -> bool:
    """True for errors a retry can cure (database unreachable or connection lost)."""
    return isinstance(exc, (OperationalError, DisconnectionError)) or (
        isinstance(exc, DBAPIError) and exc.connection_invalidated
    )


def heartbeat_timeout() -> timedelta:
    """How old a running job's heartbeat may get before the job counts as abandoned."""
    return timedelta(seconds=get_settings().job_heartbeat_timeout_s)


def abandoned(now: datetime) -> ColumnElement[bool]:
    """SQL: the job is ``running`` but its worker stopped beating (or never did) for the timeout."""
    job = ProcessingJob
    last_sign_of_life = func.coalesce(job.heartbeat_at, job.started_at)
    return and_(job.status == "running", last_sign_of_life < now - heartbeat_timeout())


def claim_job(session: Session, job_id: int, kind: str, task_id: str, now: datetime) -> Claim | None:
    """Move job ``job_id`` of ``kind`` to ``running``; ``None`` when it is finished or held by a live claim.

    Claimable: ``queued``; ``running`` under the same Celery task id (a retry of this task); or
    ``running`` with a stale heartbeat (:func:`abandoned`: its worker died).
    """
    job = ProcessingJob
    row = session.execute(
        update(job)
        .where(
            job.id == job_id,
            job.kind == kind,
            or_(job.status == "queued", and_(job.status == "running", job.celery_task_id == task_id), abandoned(now)),
        )
        .values(
            status="running",
            attempts=job.attempts + 1,
            started_at=now,
            heartbeat_at=now,
            finished_at=None,
            celery_task_id=task_id,
            error=None,
        )
        .returning(job.flight_id, job.component_id, job.operator_id, job.attempts)
    ).one_or_none()
    if row is None:
        return None
    return Claim(job_id, row.flight_id, row.component_id, row.operator_id, row.attempts)


def beat(session: Session, claim: Claim, now: datetime) -> bool:
    """Refresh the heartbeat of a job still held by ``claim``; False once another claim took over."""
    job = ProcessingJob
    updated = rows_matched(
        session,
        update(job)
        .where(job.id == claim.job_id, job.status == "running", job.attempts == claim.attempt)
        .values(heartbeat_at=now),
    )
    return updated == 1


@contextmanager
def heartbeat(sessions: sessionmaker[Session], claim: Claim, interval_s: float | None = None) -> Iterator[None]:
    """Beat for ``claim`` every ``interval_s`` (default: settings) in a thread while the block runs."""
    interval = get_settings().job_heartbeat_interval_s if interval_s is None else interval_s
    stop = threading.Event()

    def run() -> None:
        while not stop.wait(interval):
            try:
                with sessions() as session:
                    held = beat(session, claim, utcnow())
                    session.commit()
                if not held:
                    return
            except Exception:  # a missed beat is retried at the next interval
                log.warning("heartbeat of job %s failed", claim.job_id, exc_info=True)

    thread = threading.Thread(target=run, name=f"gearlife-heartbeat-{claim.job_id}", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join(timeout=5)


def close_job(
    session: Session,
    claim: Claim,
    status: Literal["succeeded", "failed"],
    now: datetime,
    result: dict[str, Any] | None = None,
    error: str | None = None,
) -> bool:
    """Finish the job if ``claim`` still holds it; False means a newer claim took over (write nothing)."""
    job = ProcessingJob
    updated = rows_matched(
        session,
        update(job)
        .where(job.id == claim.job_id, job.status == "running", job.attempts == claim.attempt)
        .values(status=status, finished_at=now, result=result, error=error),
    )
    return updated == 1


def describe_error(exc: BaseException, expected: tuple[type[BaseException], ...], job_id: int) -> str:
    """The message stored for a failed job (shown to clients): the error itself when expected, else a
    generic message with a reference under which the detail is logged."""
    if isinstance(exc, expected):
        return str(exc)
    reference = uuid.uuid4().hex[:12]
    log.error("job %s failed with an internal error, reference %s", job_id, reference, exc_info=exc)
    return f"internal error (reference {reference}); the detail is in the worker log"


def run_job(
    sessions: sessionmaker[Session],
    steps: JobSteps[In, R],
    job_id: int,
    task_id: str,
    expected_errors: tuple[type[BaseException], ...] = (),
) -> Outcome:
    """Claim, load, compute and record one job; transient database errors propagate for a retry.

    Once claimed, any other error fails the job for good with its reason, so a bad input (or a
    bug) is never retried forever; ``expected_errors`` are input errors whose message is shown as is.
    """
    with sessions() as session:
        claim = claim_job(session, job_id, steps.kind, task_id, utcnow())
        session.commit()
    if claim is None:
        log.info("%s job %s: nothing to do (finished, unknown, or held by another delivery)", steps.kind, job_id)
        return "skipped"
    with heartbeat(sessions, claim):
        try:
            with sessions() as session:
                inputs = steps.load(session, claim)
                session.commit()
            result = steps.compute(inputs)
            return _close(
                sessions,
                claim,
                "succeeded",
                lambda session: steps.record(session, claim, result),
                result=steps.summarise(result),
            )
        except Exception as exc:
            if is_transient(exc):
                raise
            error = describe_error(exc, expected_errors, job_id)
            return _close(
                sessions, claim, "failed", lambda session: steps.record_failure(session, claim, error), error=error
            )


def _close(
    sessions: sessionmaker[Session],
    claim: Claim,
    status: Literal["succeeded", "failed"],
    write: Callable[[Session], None],
    result: dict[str, Any] | None = None,
    error: str | None = None,
) -> Outcome:
    """One transaction: close the job under ``claim`` and ``write`` the outputs, or nothing at all."""
    with sessions() as session:
        if not close_job(session, claim, status, utcnow(), result=result, error=error):
            log.warning("job %s: claim %d was superseded; its outcome is discarded", claim.job_id, claim.attempt)
            session.rollback()
            return "skipped"
        write(session)
        session.commit()
    return status
