"""Task glue: transient database errors are retried with backoff, other errors are not."""

from __future__ import annotations

import pytest
from sqlalchemy.exc import IntegrityError, OperationalError

import worker.tasks as tasks


@pytest.fixture(autouse=True)
def _isolated(settings) -> None:
    """The task builds its session factory from this test's settings."""


def flaky(failures: list[Exception]):
    """A stand-in for ``run_job`` raising ``failures`` one per call, then succeeding; records calls."""
    calls: list[str] = []

    def run_job(sessions, steps, job_id, task_id, expected_errors):
        calls.append(task_id)
        if failures:
            raise failures.pop(0)
        return "succeeded"

    return run_job, calls


def database_down() -> OperationalError:
    return OperationalError("SELECT 1", {}, Exception("connection refused"))


def test_transient_errors_are_retried_under_the_same_task_id(monkeypatch: pytest.MonkeyPatch) -> None:
    run_job, calls = flaky([database_down(), database_down()])
    monkeypatch.setattr(tasks, "run_job", run_job)
    assert tasks.process_flight.apply(args=[7], task_id="t-1").get() == "succeeded"
    assert calls == ["t-1", "t-1", "t-1"]  # the job's claim is re-taken by the retry


def test_retries_stop_at_the_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    run_job, calls = flaky([database_down() for _ in range(tasks.MAX_RETRIES + 5)])
    monkeypatch.setattr(tasks, "run_job", run_job)
    with pytest.raises(OperationalError):
        tasks.process_flight.apply(args=[7], task_id="t-1").get()
    assert len(calls) == tasks.MAX_RETRIES + 1


def test_other_database_errors_are_not_retried(monkeypatch: pytest.MonkeyPatch) -> None:
    run_job, calls = flaky([IntegrityError("INSERT", {}, Exception("duplicate key"))])
    monkeypatch.setattr(tasks, "run_job", run_job)
    with pytest.raises(IntegrityError):
        tasks.process_flight.apply(args=[7], task_id="t-1").get()
    assert calls == ["t-1"]
