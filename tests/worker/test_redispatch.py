"""The re-dispatch sweep sends a job again only when its last message is older than the grace, once cluster-wide."""

from __future__ import annotations

import threading
import time
from datetime import timedelta

import pytest
from sqlalchemy import select, update
from sqlalchemy.orm import Session

from app.db import get_sessionmaker, utcnow
from app.processing import queue as dispatch
from app.processing.redispatch import claim_redispatch, redispatch_grace, redispatch_stale_jobs
from app.processing.tables import ProcessingJob
from app.processing.task_names import PROCESS_FLIGHT_TASK, TASK_BY_KIND

Sent = list[tuple[str, int]]


@pytest.fixture
def backlog(queued_job, sample_csv: bytes, db_session: Session) -> list[int]:
    """Ids of three jobs queued an hour ago whose publish failed (never reached the broker)."""
    jobs = [queued_job(sample_csv + f"{i}.0,0.0,0.0\n".encode()) for i in range(3)]
    ids = [job.id for job in jobs]
    db_session.execute(
        update(ProcessingJob).where(ProcessingJob.id.in_(ids)).values(created_at=utcnow() - timedelta(hours=1))
    )
    db_session.commit()
    return ids


def sweep(sent: Sent) -> int:
    return redispatch_stale_jobs(get_sessionmaker(), TASK_BY_KIND, lambda name, job_id: sent.append((name, job_id)))


def age_dispatches(session: Session, by: timedelta) -> None:
    """Move the jobs' last dispatch (all just now) ``by`` into the past: time passing without a sweep."""
    session.execute(
        update(ProcessingJob).where(ProcessingJob.dispatched_at.is_not(None)).values(dispatched_at=utcnow() - by)
    )
    session.commit()


def test_sweeps_within_the_grace_send_each_job_once(backlog: list[int], db_session: Session) -> None:
    sent: Sent = []
    for _ in range(3):
        sweep(sent)
    assert sorted(job_id for _, job_id in sent) == backlog  # 3 messages, not 9
    age_dispatches(db_session, redispatch_grace() + timedelta(seconds=1))
    sweep(sent)
    sweep(sent)
    assert sorted(job_id for _, job_id in sent) == sorted(backlog * 2)  # re-sent once more after the grace


def test_the_apps_publish_counts_as_a_dispatch(
    backlog: list[int], db_session: Session, monkeypatch: pytest.MonkeyPatch
) -> None:
    published: Sent = []
    monkeypatch.setattr(dispatch.celery_app, "send_task", lambda name, args, **_: published.append((name, *args)))
    for job_id in backlog:
        assert dispatch.dispatch_job(job_id, "process_flight")
    db_session.expire_all()
    dispatched_at = db_session.scalars(select(ProcessingJob.dispatched_at).order_by(ProcessingJob.id)).all()
    assert all(utcnow() - at < timedelta(seconds=10) for at in dispatched_at)
    sent: Sent = []
    sweep(sent)
    assert (len(published), sent) == (3, [])


def test_a_failed_publish_leaves_the_job_for_the_sweep(
    backlog: list[int], db_session: Session, monkeypatch: pytest.MonkeyPatch
) -> None:
    def broker_down(*_: object, **__: object) -> None:
        raise ConnectionError("broker down")

    monkeypatch.setattr(dispatch.celery_app, "send_task", broker_down)
    assert not dispatch.dispatch_job(backlog[0], "process_flight")
    assert db_session.scalar(select(ProcessingJob.dispatched_at).where(ProcessingJob.id == backlog[0])) is None
    sent: Sent = []
    sweep(sent)
    assert [job_id for _, job_id in sent] == backlog


def test_a_sweep_during_another_nodes_sends_skips_its_jobs(backlog: list[int]) -> None:
    sent_here: Sent = []
    sent_there: Sent = []

    def send_while_the_other_node_sweeps(name: str, job_id: int) -> None:
        sent_here.append((name, job_id))
        if len(sent_here) == 1:
            sweep(sent_there)

    redispatch_stale_jobs(get_sessionmaker(), TASK_BY_KIND, send_while_the_other_node_sweeps)
    assert (sorted(job_id for _, job_id in sent_here), sent_there) == (backlog, [])


def test_racing_sweepers_claim_each_resend_once(backlog: list[int]) -> None:
    """Node B sweeps while node A's claim is still uncommitted: B waits for A's row locks, then finds nothing."""
    sent_by_b: Sent = []
    with get_sessionmaker()() as session_a:
        claimed_by_a = claim_redispatch(session_a, utcnow(), set(TASK_BY_KIND), redispatch_grace(), redispatch_grace())
        node_b = threading.Thread(target=sweep, args=(sent_by_b,))
        node_b.start()
        time.sleep(0.5)  # B is blocked on A's uncommitted UPDATE
        assert node_b.is_alive()
        session_a.commit()
    node_b.join(timeout=30)
    assert sorted(job_id for job_id, _ in claimed_by_a) == backlog
    assert sent_by_b == []


def test_a_published_job_whose_dispatch_time_cannot_be_written_is_still_a_success(
    backlog: list[int], monkeypatch: pytest.MonkeyPatch
) -> None:
    from sqlalchemy.exc import OperationalError

    def database_down(*_: object) -> None:
        raise OperationalError("UPDATE processing_jobs", {}, Exception("database went away"))

    published: Sent = []
    monkeypatch.setattr(dispatch.celery_app, "send_task", lambda name, args, **_: published.append((name, *args)))
    monkeypatch.setattr(dispatch, "mark_dispatched", database_down)
    # the upload's answer is not an error: the message went out
    assert dispatch.dispatch_job(backlog[0], "process_flight")
    assert published == [(PROCESS_FLIGHT_TASK, backlog[0])]
