"""The Celery application and publishing jobs to it. The database row is the truth: a failed send
leaves the job ``queued`` for the worker's re-dispatch sweep, so a broker outage never loses work.

The app publishes by task name (:mod:`app.processing.task_names`) and never imports ``worker``;
a worker (``celery -A worker.celery_app`` or ``gearlife worker``) imports the task modules by name.
"""

from __future__ import annotations

import logging

from celery import Celery
from kombu import Queue
from sqlalchemy.exc import SQLAlchemyError

from app.config import get_settings
from app.db import get_sessionmaker, utcnow
from app.observability import tasks as observability
from app.processing.redispatch import mark_dispatched
from app.processing.task_names import BAND_QUEUE, PRIMARY_QUEUE, TASK_BY_KIND, UNCERTAINTY_BAND_TASK

#: at most ~1 s of retrying before giving up (the upload has already been committed)
PUBLISH_RETRY_POLICY = {"max_retries": 2, "interval_start": 0.0, "interval_step": 0.5, "interval_max": 0.5}

log = logging.getLogger(__name__)


#: task modules a worker imports when it starts (by name: the app never imports them)
WORKER_TASK_MODULES = ["worker.tasks"]


def make_celery() -> Celery:
    """Celery app configured from :class:`app.config.Settings`; a worker started on it loads
    :data:`WORKER_TASK_MODULES`, a publisher never does."""
    settings = get_settings()
    app = Celery("gearlife", broker=settings.broker_url, include=WORKER_TASK_MODULES)
    app.conf.update(
        task_acks_late=True,
        task_reject_on_worker_lost=True,
        worker_prefetch_multiplier=1,
        task_ignore_result=True,
        result_backend=None,
        task_serializer="json",
        accept_content=["json"],
        broker_connection_retry_on_startup=True,
        broker_transport_options={"visibility_timeout": 3600},
        worker_hijack_root_logger=False,
        task_default_queue=PRIMARY_QUEUE,
        # a worker started without -Q consumes both; `gearlife worker` picks one (see app.cli.main.worker)
        task_queues=(Queue(PRIMARY_QUEUE), Queue(BAND_QUEUE)),
        task_routes={UNCERTAINTY_BAND_TASK: {"queue": BAND_QUEUE}},
    )
    return app


celery_app = make_celery()
observability.install()  # task metrics and log context; its signals fire in worker processes only


def use_broker(url: str) -> None:
    """Point :data:`celery_app` at another broker (tests: the URL is otherwise fixed from Settings
    when this module is first imported). Kombu keeps one connection pool per URL; this only
    makes the app pick the pool for ``url`` next time."""
    celery_app.conf.broker_url = url
    celery_app._pool = None
    celery_app.amqp._producer_pool = None


def send_job(kind: str, job_id: int) -> None:
    """Publish the task of job kind ``kind`` for ``job_id`` (raises if the broker cannot be reached)."""
    celery_app.send_task(TASK_BY_KIND[kind], args=[job_id], retry=True, retry_policy=PUBLISH_RETRY_POLICY)


def dispatch_job(job_id: int, kind: str) -> bool:
    """Publish job ``job_id`` and record it on the job; False (and a warning) if the broker cannot be reached.

    The recorded ``dispatched_at`` keeps the re-dispatch sweep from sending the job again within its grace.
    """
    try:
        send_job(kind, job_id)
    except Exception:  # kombu/redis raise several unrelated types for an unreachable broker
        log.warning("could not dispatch job %s (%s); it stays queued for re-dispatch", job_id, kind, exc_info=True)
        return False
    try:
        with get_sessionmaker()() as session:
            mark_dispatched(session, job_id, utcnow())
            session.commit()
    except SQLAlchemyError:  # published all the same: at worst the sweep sends it once more, the claim dedups
        log.warning("job %s published but its dispatch time was not recorded", job_id, exc_info=True)
    return True
