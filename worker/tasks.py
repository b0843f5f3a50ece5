"""Celery tasks and worker signals: thin glue from a message to :mod:`app.processing`.

Each task runs a :class:`app.processing.jobs.JobSteps` with :func:`app.processing.jobs.run_job`;
transient database errors are retried with exponential backoff, everything else fails the job once.
"""

from __future__ import annotations

import os
import socket
from datetime import timedelta
from typing import Any

from celery import Task
from celery.signals import worker_process_init, worker_ready, worker_shutdown
from celery.utils.time import get_exponential_backoff_interval

from app.config import get_settings
from app.db import get_engine, get_sessionmaker
from app.processing.jobs import JobSteps, Outcome, is_transient, run_job
from app.processing.observation import INPUT_ERRORS
from app.processing.redispatch import Sweeper, redispatch_stale_jobs
from app.processing.service import PROCESS_FLIGHT_STEPS, RECOMPUTE_STEPS, forget_worker, record_worker_seen
from app.processing.task_names import (
    PROCESS_FLIGHT_TASK,
    RECOMPUTE_FATIGUE_TASK,
    TASK_BY_KIND,
    UNCERTAINTY_BAND_TASK,
)
from app.uncertainty.service import BAND_STEPS, dispatch_band_of
from worker.celery_app import celery_app

#: this worker node in ``worker_heartbeats``
NODE_NAME = f"{socket.gethostname()}:{os.getpid()}"
MAX_RETRIES = 10
RETRY_BACKOFF_MAX_S = 300


def run_with_retry(
    task: Task, steps: JobSteps[Any, Any], job_id: int, expected_errors: tuple[type[BaseException], ...]
) -> Outcome:
    """Run ``steps`` for ``job_id``; a transient database error is retried with jittered exponential backoff."""
    try:
        return run_job(get_sessionmaker(), steps, job_id, task.request.id or f"local-{job_id}", expected_errors)
    except Exception as exc:
        if not is_transient(exc):
            raise
        countdown = get_exponential_backoff_interval(2, task.request.retries, RETRY_BACKOFF_MAX_S, full_jitter=True)
        raise task.retry(exc=exc, countdown=countdown, max_retries=MAX_RETRIES) from exc


@celery_app.task(name=PROCESS_FLIGHT_TASK, bind=True)
def process_flight(self: Task, job_id: int) -> str:
    """Decode, observe and accumulate the damage of the flight of job ``job_id``; then publish its band job."""
    outcome = run_with_retry(self, PROCESS_FLIGHT_STEPS, job_id, expected_errors=INPUT_ERRORS)
    if outcome == "succeeded":
        with get_sessionmaker()() as session:
            dispatch_band_of(session, job_id)
    return outcome


@celery_app.task(name=RECOMPUTE_FATIGUE_TASK, bind=True)
def recompute_fatigue(self: Task, job_id: int) -> str:
    """Recompute the fatigue of the component (or operator) of job ``job_id`` from cached observations."""
    return run_with_retry(self, RECOMPUTE_STEPS, job_id, expected_errors=())


@celery_app.task(name=UNCERTAINTY_BAND_TASK, bind=True)
def uncertainty_band(self: Task, job_id: int) -> str:
    """Monte Carlo load and damage bands of the flight of job ``job_id`` (low-priority queue)."""
    return run_with_retry(self, BAND_STEPS, job_id, expected_errors=INPUT_ERRORS)


def send_job(task_name: str, job_id: int) -> None:
    """Publish ``task_name(job_id)`` to the broker."""
    celery_app.send_task(task_name, args=[job_id])


def sweep_stale_jobs(unsent_grace: timedelta) -> int:
    """Re-dispatch stale jobs of every kind (see :func:`app.processing.redispatch.claim_redispatch`)."""
    return redispatch_stale_jobs(get_sessionmaker(), TASK_BY_KIND, send_job, unsent_grace)


def report_alive() -> None:
    """Record this worker node as consuming (read by ``/health/ready``)."""
    record_worker_seen(get_sessionmaker(), NODE_NAME)


_sweeper = Sweeper(sweep_stale_jobs, report_alive, get_settings().sweep_interval_s)


@worker_process_init.connect
def _own_connections_after_fork(**_: object) -> None:
    """A prefork child must not reuse database connections inherited from the parent."""
    get_engine().dispose(close=False)


@worker_ready.connect
def _start_sweeper(**_: object) -> None:
    _sweeper.start()


@worker_shutdown.connect
def _stop_sweeper(**_: object) -> None:
    _sweeper.stop()
    forget_worker(get_sessionmaker(), NODE_NAME)
