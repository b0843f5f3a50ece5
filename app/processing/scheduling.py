"""Queueing processing jobs; the caller commits, then publishes them (:func:`app.processing.queue.dispatch_job`)."""

from __future__ import annotations

from sqlalchemy import select, update
from sqlalchemy.orm import Session

from app.db import rows_matched
from app.flights.tables import Flight
from app.processing.tables import PROCESS_FLIGHT, RECOMPUTE_FATIGUE, ProcessingJob


def queue_flight_job(session: Session, flight_id: int) -> ProcessingJob | None:
    """Queue the flight's job again (reprocess); None if it is queued or running already. Caller commits."""
    job = queue_job_of_flight(session, flight_id, PROCESS_FLIGHT)
    session.execute(
        update(Flight).where(Flight.id == flight_id, Flight.status == "failed").values(status="received", error=None)
    )
    return job


def queue_job_of_flight(session: Session, flight_id: int, kind: str) -> ProcessingJob | None:
    """Queue the flight's job of ``kind`` (one per flight and kind; again once finished); None if it is queued
    or running already. Caller commits."""
    job = session.scalars(
        select(ProcessingJob).where(ProcessingJob.flight_id == flight_id, ProcessingJob.kind == kind)
    ).one_or_none()
    if job is None:
        job = ProcessingJob(flight_id=flight_id, kind=kind, status="queued")
        session.add(job)
        session.flush()
        return job
    requeued = rows_matched(
        session,
        update(ProcessingJob)
        .where(ProcessingJob.id == job.id, ProcessingJob.status.in_(("succeeded", "failed")))
        .values(status="queued", dispatched_at=None, error=None, result=None, started_at=None, finished_at=None),
    )
    return job if requeued == 1 else None


def queue_recompute(session: Session, operator_id: int, component_id: int | None) -> ProcessingJob:
    """A recompute job for a component (or the whole operator with None); an already queued one is reused."""
    queued = session.scalars(
        select(ProcessingJob).where(
            ProcessingJob.kind == RECOMPUTE_FATIGUE,
            ProcessingJob.status == "queued",
            ProcessingJob.operator_id == operator_id,
            ProcessingJob.component_id.is_(None)
            if component_id is None
            else ProcessingJob.component_id == component_id,
        )
    ).first()
    if queued is not None:
        return queued
    job = ProcessingJob(kind=RECOMPUTE_FATIGUE, status="queued", operator_id=operator_id, component_id=component_id)
    session.add(job)
    session.flush()
    return job
