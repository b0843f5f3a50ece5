"""Job lifecycle (app.processing.jobs): claim, fencing, heartbeat, failure reasons; and the flight job's
first stages on files it cannot process."""

from __future__ import annotations

from dataclasses import replace
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest
from sqlalchemy import update
from sqlalchemy.exc import OperationalError
from sqlalchemy.orm import Session

from app.db import get_sessionmaker, utcnow
from app.flights.tables import Flight, FlightFile
from app.processing.jobs import Claim, JobSteps, beat, claim_job, close_job, heartbeat, heartbeat_timeout, run_job
from app.processing.observation import INPUT_ERRORS, FlightInputs, process_file
from app.processing.redispatch import redispatch_stale_jobs
from app.processing.service import PROCESS_FLIGHT_STEPS, load_flight, record_flight_failure
from app.processing.tables import PROCESS_FLIGHT, ProcessingJob
from app.processing.task_names import PROCESS_FLIGHT_TASK, TASK_BY_KIND
from models.flight_data import read_flight_header
from models.flight_data.attributes import recorded_start
from models.flight_data.hdf5 import STRUCTURE_CHECK_VERSION
from models.flight_data.summary import FlightSummary, summarise_flight
from tests.hostile_files import accepted_corpus, build, refused_corpus, write_victim

from .conftest import sample_flight


def record_summary(session: Session, claim: Claim, summary: FlightSummary) -> None:
    session.execute(
        update(Flight)
        .where(Flight.id == claim.flight_id)
        .values(
            status="processed",
            parameters=summary.parameters,
            sample_rates=summary.sample_rates,
            duration_s=summary.duration_s,
            recorded_start=summary.recorded_start,
            file_attributes=summary.file_attributes,
        )
    )


#: the flight job's load and failure steps around a summary-only computation: the lifecycle without the observer
SUMMARY_STEPS: JobSteps[FlightInputs, FlightSummary] = JobSteps(
    kind=PROCESS_FLIGHT,
    load=load_flight,
    compute=lambda inputs: summarise_flight(read_flight_header(inputs.path)),
    record=record_summary,
    record_failure=record_flight_failure,
    summarise=lambda summary: {
        "parameter_count": len(summary.parameters),
        "duration_s": summary.duration_s,
        "notes": summary.notes,
    },
)


def run(job_id: int, task_id: str = "task-1", steps: JobSteps = SUMMARY_STEPS) -> str:
    return run_job(get_sessionmaker(), steps, job_id, task_id, expected_errors=INPUT_ERRORS)


def reload(session: Session, job: ProcessingJob) -> tuple[ProcessingJob, Flight]:
    session.expire_all()
    job = session.get(ProcessingJob, job.id)
    return job, session.get(Flight, job.flight_id)


def test_summary_matches_the_written_flight() -> None:
    summary = summarise_flight(sample_flight().header())
    assert summary.parameters == ["Acceleration Normal", "Pitch"]
    assert summary.sample_rates == {"Acceleration Normal": 50.0, "Pitch": 10.0}
    assert summary.duration_s == pytest.approx(20.0)  # 1000 samples / 50 Hz
    assert summary.recorded_start == datetime(2026, 3, 1, 10, 15, tzinfo=UTC)


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (1772360100, datetime(2026, 3, 1, 10, 15, tzinfo=UTC)),  # POSIX seconds (FlightDataAccessor)
        ("1772360100.5", datetime(2026, 3, 1, 10, 15, 0, 500000, tzinfo=UTC)),
        ("2026-03-01T11:15:00+01:00", datetime(2026, 3, 1, 10, 15, tzinfo=UTC)),
        ("2026-03-01 10:15:00", datetime(2026, 3, 1, 10, 15, tzinfo=UTC)),  # naive is read as UTC
    ],
)
def test_recorded_start_formats(value: object, expected: datetime | None) -> None:
    assert recorded_start({"start_datetime": value}) == expected
    assert recorded_start({}) is None


def test_a_job_records_its_result_once_claimed(queued_job, sample_csv: bytes, db_session: Session) -> None:
    job = queued_job(sample_csv)
    assert run(job.id) == "succeeded"
    job, flight = reload(db_session, job)
    assert (job.status, job.attempts, job.error) == ("succeeded", 1, None)
    assert job.started_at <= job.heartbeat_at <= job.finished_at
    assert job.result == {"parameter_count": 2, "duration_s": pytest.approx(20.0), "notes": []}
    assert flight.status == "processed"
    assert flight.parameters == ["Acceleration Normal", "Pitch"]
    assert flight.duration_s == pytest.approx(20.0)


def test_second_delivery_is_a_no_op(queued_job, sample_csv: bytes, db_session: Session) -> None:
    job = queued_job(sample_csv)
    assert run(job.id, "task-1") == "succeeded"
    _, flight = reload(db_session, job)
    updated_at = flight.updated_at
    assert run(job.id, "task-1") == "skipped"  # same message redelivered
    assert run(job.id, "task-2") == "skipped"  # re-dispatched copy
    job, flight = reload(db_session, job)
    assert (job.status, job.attempts, flight.updated_at) == ("succeeded", 1, updated_at)


def test_a_superseded_claim_writes_nothing(queued_job, sample_csv: bytes, db_session: Session) -> None:
    job = queued_job(sample_csv)
    now = utcnow()
    first = claim_job(db_session, job.id, PROCESS_FLIGHT, "task-1", now)
    assert first is not None and first.attempt == 1
    assert claim_job(db_session, job.id, PROCESS_FLIGHT, "task-2", now) is None  # held by a live claim
    later = now + heartbeat_timeout() + timedelta(seconds=1)  # no heartbeat since: the first worker is dead
    second = claim_job(db_session, job.id, PROCESS_FLIGHT, "task-2", later)
    assert second is not None and second.attempt == 2
    assert not close_job(db_session, first, "succeeded", later)
    assert close_job(db_session, second, "succeeded", later)
    db_session.commit()
    assert reload(db_session, job)[0].status == "succeeded"


def test_claim_is_for_its_kind_only(queued_job, sample_csv: bytes, db_session: Session) -> None:
    job = queued_job(sample_csv)
    assert claim_job(db_session, job.id, "recompute_fatigue", "task-1", utcnow()) is None
    assert claim_job(db_session, job.id + 1000, PROCESS_FLIGHT, "task-1", utcnow()) is None


def test_a_beating_job_is_not_taken_over(queued_job, sample_csv: bytes, db_session: Session) -> None:
    job = queued_job(sample_csv)
    start = utcnow()
    claim = claim_job(db_session, job.id, PROCESS_FLIGHT, "task-1", start)
    db_session.commit()
    later = start + 2 * heartbeat_timeout()
    assert beat(db_session, claim, later - timedelta(seconds=1))  # the worker is alive
    assert claim_job(db_session, job.id, PROCESS_FLIGHT, "task-2", later) is None
    db_session.rollback()


def test_the_heartbeat_thread_beats_while_the_job_runs(queued_job, sample_csv: bytes, db_session: Session) -> None:
    import time

    job = queued_job(sample_csv)
    claim = claim_job(db_session, job.id, PROCESS_FLIGHT, "task-1", utcnow() - timedelta(hours=1))
    db_session.commit()
    with heartbeat(get_sessionmaker(), claim, interval_s=0.05):
        time.sleep(0.5)
    job, _ = reload(db_session, job)
    assert utcnow() - job.heartbeat_at < timedelta(seconds=5)


def test_malformed_file_fails_once_with_a_clear_error(queued_job, db_session: Session) -> None:
    job = queued_job(b"# gearlife-qar-csv 1\nTime [s],Pitch [deg]\n0.0,1.0\n0.1,abc\n")
    assert run(job.id, steps=PROCESS_FLIGHT_STEPS) == "failed"
    job, flight = reload(db_session, job)
    assert (job.status, job.attempts, flight.status) == ("failed", 1, "failed")
    assert "line 4" in job.error and "not a finite number" in job.error
    assert flight.error == job.error
    assert run(job.id, "task-2") == "skipped"  # failed is final


def test_a_file_the_observer_cannot_use_fails_with_its_reason(queued_job, sample_csv: bytes, db_session) -> None:
    job = queued_job(sample_csv)  # normal acceleration and pitch only
    assert run(job.id, steps=PROCESS_FLIGHT_STEPS) == "failed"
    job, flight = reload(db_session, job)
    assert flight.status == "failed" and flight.error == job.error
    assert flight.error.startswith("required channel(s) not recorded") and "'Gear (L) On Ground'" in flight.error


def test_missing_stored_file_fails_without_showing_internals(
    queued_job, sample_csv: bytes, settings, db_session: Session
) -> None:
    job = queued_job(sample_csv)
    for path in settings.resolved_storage_dir.iterdir():
        path.unlink()
    assert run(job.id) == "failed"
    job, flight = reload(db_session, job)
    assert flight.status == "failed" and flight.error == "flight file not found or unreadable"
    assert str(settings.resolved_storage_dir) not in flight.error


def test_unexpected_error_fails_as_internal(queued_job, sample_csv: bytes, db_session: Session) -> None:
    def broken(_: object) -> object:
        raise ZeroDivisionError("bug")

    job = queued_job(sample_csv)
    assert run(job.id, steps=JobSteps(**{**SUMMARY_STEPS.__dict__, "compute": broken})) == "failed"
    job, flight = reload(db_session, job)
    assert job.error.startswith("internal error (reference ") and flight.status == "failed"
    assert "ZeroDivisionError" not in job.error and "bug" not in job.error  # the detail goes to the log only


def test_transient_error_propagates_and_the_retry_reclaims(queued_job, sample_csv: bytes, db_session: Session) -> None:
    def database_down(_: object) -> object:
        raise OperationalError("SELECT 1", {}, Exception("connection refused"))

    job = queued_job(sample_csv)
    with pytest.raises(OperationalError):
        run(job.id, "task-1", steps=JobSteps(**{**SUMMARY_STEPS.__dict__, "compute": database_down}))
    job, flight = reload(db_session, job)
    assert (job.status, job.attempts, flight.status) == ("running", 1, "processing")
    assert run(job.id, "task-other") == "skipped"  # still held by task-1's claim
    assert run(job.id, "task-1") == "succeeded"  # Celery's retry keeps the task id
    job, flight = reload(db_session, job)
    assert (job.status, job.attempts, flight.status) == ("succeeded", 2, "processed")


def test_redispatch_sends_stale_jobs_only(queued_job, sample_csv: bytes, db_session: Session) -> None:
    fresh = queued_job(sample_csv)
    old = queued_job(sample_csv + b"0.0,0.0,0.0\n")  # a different file: another flight
    abandoned = queued_job(sample_csv + b"1.0,0.0,0.0\n")
    done = queued_job(sample_csv + b"2.0,0.0,0.0\n")
    hour_ago = utcnow() - timedelta(hours=1)
    db_session.execute(
        update(ProcessingJob).where(ProcessingJob.id.in_([old.id, abandoned.id, done.id])).values(created_at=hour_ago)
    )
    db_session.execute(
        update(ProcessingJob)
        .where(ProcessingJob.id == abandoned.id)
        .values(status="running", started_at=hour_ago, heartbeat_at=hour_ago)
    )
    db_session.execute(update(ProcessingJob).where(ProcessingJob.id == done.id).values(status="succeeded"))
    db_session.commit()
    sent: list[tuple[str, int]] = []
    send = lambda name, job_id: sent.append((name, job_id))  # noqa: E731
    assert redispatch_stale_jobs(get_sessionmaker(), TASK_BY_KIND, send) == 2
    assert sent == [(PROCESS_FLIGHT_TASK, old.id), (PROCESS_FLIGHT_TASK, abandoned.id)]
    sent.clear()
    redispatch_stale_jobs(get_sessionmaker(), TASK_BY_KIND, send, unsent_grace=timedelta(0))  # start-up sweep
    assert [job_id for _, job_id in sent] == [fresh.id]  # old and abandoned were just sent: within their grace


@pytest.mark.parametrize("name", sorted(refused_corpus(Path("victim.h5"))))
def test_worker_refuses_the_hostile_corpus_like_the_upload(queued_job, db_session: Session, tmp_path, name) -> None:
    """A hostile file that reached storage (e.g. before the upload check existed) fails with the same reason."""
    victim = write_victim(tmp_path / "victim.h5")
    builder, message = refused_corpus(victim)[name]
    job = queued_job(build(tmp_path / f"{name}.h5", builder, victim))
    assert run(job.id, steps=PROCESS_FLIGHT_STEPS) == "failed"
    job, flight = reload(db_session, job)
    assert flight.status == "failed" and message in flight.error and "internal" not in flight.error
    assert flight.parameters is None


@pytest.mark.parametrize("name", sorted(accepted_corpus(Path("marker"))))
def test_hostile_root_attributes_are_stored_bounded(queued_job, db_session: Session, tmp_path, name) -> None:
    """Array-valued, huge, non-finite, compound and pickled root attributes: stored JSON-safe or left out."""
    marker = tmp_path / "unpickled"
    builder, check = accepted_corpus(marker)[name]
    job = queued_job(build(tmp_path / f"{name}.h5", builder, tmp_path / "victim.h5"))
    assert run(job.id) == "succeeded"
    job, flight = reload(db_session, job)
    assert flight.status == "processed" and flight.parameters == ["Pitch"]
    assert check(flight.file_attributes), flight.file_attributes


@pytest.mark.parametrize("mark", [None, STRUCTURE_CHECK_VERSION - 1, STRUCTURE_CHECK_VERSION])
def test_the_worker_walks_a_file_only_if_the_upload_check_did_not(
    queued_job, db_session: Session, tmp_path, monkeypatch, mark
) -> None:
    """A file that passed the current upload structure check is not walked again; one stored without it (or
    under older rules) is; the summary is the upload check's either way."""
    from models.flight_data import hdf5
    from tests.fda_files import write_fda_touchdown

    walks = []
    walk = hdf5.check_structure
    monkeypatch.setattr(hdf5, "check_structure", lambda f, limits: walks.append(f.filename) or walk(f, limits))
    job = queued_job(write_fda_touchdown(tmp_path / "touchdown.hdf5").read_bytes())
    db_session.execute(update(FlightFile).values(structure_check_version=mark))
    db_session.commit()
    with get_sessionmaker()() as session:
        claim = claim_job(session, job.id, PROCESS_FLIGHT, "task-1", utcnow())
        assert claim is not None
        inputs = load_flight(session, claim)
    assert inputs.structure_checked == (mark == STRUCTURE_CHECK_VERSION)
    outcome = process_file(replace(inputs, cached=True))  # the decode and summary, without the observer
    assert len(walks) == (0 if mark == STRUCTURE_CHECK_VERSION else 1)
    assert outcome.summary == summarise_flight(read_flight_header(inputs.path))


def test_fda_file_is_recorded_with_its_start_duration_and_safe_attributes(
    queued_job, db_session: Session, tmp_path
) -> None:
    from tests.fda_files import DURATION, START, gzip_file, write_fda_touchdown

    job = queued_job(gzip_file(write_fda_touchdown(tmp_path / "touchdown.hdf5")).read_bytes())
    assert run(job.id) == "succeeded"
    job, flight = reload(db_session, job)
    assert flight.status == "processed" and flight.recorded_start == START
    assert flight.duration_s == DURATION
    assert flight.file_attributes["frequencies"] == [0.25, 1.0, 4.0, 8.0]
    assert flight.file_attributes["aircraft_info"]["Tail Number"] == "G-FDAX"
    assert "Flight Number" not in flight.parameters and "Gear (R) On Ground" in flight.parameters
    assert any("Flight Number" in note for note in job.result["notes"])


def test_parquet_file_is_recorded(queued_job, db_session: Session, tmp_path) -> None:
    from models.flight_data import write_parquet

    from .conftest import sample_flight

    write_parquet(sample_flight(), tmp_path / "f.parquet")
    job = queued_job((tmp_path / "f.parquet").read_bytes())
    assert run(job.id) == "succeeded"
    job, flight = reload(db_session, job)
    assert flight.sample_rates == {"Acceleration Normal": 50.0, "Pitch": 10.0}
    assert flight.recorded_start == datetime(2026, 3, 1, 10, 15, tzinfo=UTC)
