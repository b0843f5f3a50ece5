"""Flight uploads and queries: content-addressed raw files, one flight per file, a processing job per flight."""

from __future__ import annotations

import fcntl
import logging
import os
import shutil
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from sqlalchemy import Select, func, select
from sqlalchemy.exc import IntegrityError, SQLAlchemyError
from sqlalchemy.orm import Session

from app.config import Settings
from app.db import utcnow
from app.fleet.schemas import CLOCK_SKEW
from app.fleet.service import RegistrationHistory
from app.flights.staging import StagedFile
from app.flights.tables import Flight, FlightFile
from app.mappings.service import operator_mapping
from app.problems import Problem
from app.processing.scheduling import queue_flight_job
from app.processing.tables import PROCESS_FLIGHT, ProcessingJob
from app.tenancy import get_owned, not_found, where_equal
from models.flight_data import (
    FlightDataError,
    ParameterMapping,
    ReadLimits,
    UnknownFormatError,
    detect_file_format,
    read_flight_header,
)
from models.flight_data.attributes import recorded_tail_numbers, same_registration
from models.flight_data.hdf5 import STRUCTURE_CHECK_VERSION
from models.flight_data.mapping import BUILTIN
from models.flight_data.summary import FlightSummary, summarise_flight

log = logging.getLogger(__name__)

FILE_SUFFIX = {"hdf5": ".h5", "csv": ".csv", "parquet": ".parquet", "hdf5.gz": ".h5.gz", "csv.gz": ".csv.gz"}
MEDIA_TYPE = {
    "hdf5": "application/x-hdf5",
    "csv": "text/csv",
    "parquet": "application/vnd.apache.parquet",
    "hdf5.gz": "application/gzip",
    "csv.gz": "application/gzip",
}


def staging_dir(storage_dir: Path) -> Path:
    """Where uploads are received before they are checked: ``<storage>/tmp``."""
    return storage_dir / "tmp"


def storage_path(operator_id: int, sha256: str, file_format: str) -> str:
    """Where a raw file lives, relative to the storage dir: ``<operator>/<sha[:2]>/<sha>.<ext>``."""
    return f"{operator_id}/{sha256[:2]}/{sha256}{FILE_SUFFIX[file_format]}"


def _flight_of_file(session: Session, operator_id: int, sha256: str) -> Flight | None:
    return session.scalars(
        select(Flight)
        .join(FlightFile, Flight.flight_file_id == FlightFile.id)
        .where(FlightFile.operator_id == operator_id, FlightFile.sha256 == sha256)
    ).one_or_none()


def _existing(flight: Flight, aircraft_id: int) -> Flight:
    """The flight already made from this file; 409 if it was uploaded for another aircraft."""
    if flight.aircraft_id != aircraft_id:
        raise Problem(
            409,
            "Conflict",
            f"this file was already uploaded for aircraft {flight.aircraft_id} (flight {flight.id})",
            "conflict",
            flight_id=flight.id,
        )
    return flight


def read_limits(settings: Settings) -> ReadLimits:
    """The bounds every flight file is read under, at upload and in the worker."""
    return ReadLimits(max_samples=settings.max_flight_samples, max_decompressed_bytes=settings.max_decompressed_bytes)


def check_flight_file(
    staged: StagedFile,
    directory: Path,
    limits: ReadLimits,
    registrations: RegistrationHistory,
    mapping: ParameterMapping = BUILTIN,
) -> tuple[str, FlightSummary]:
    """Format of the staged file (415 if unknown) and the summary the worker will record, computed by
    the worker's own code after checking structure and that every sample decodes in bounded memory
    (422 if malformed, hostile or larger than the limits), names resolved by the operator's
    ``mapping``; 422 if the file records another tail number than the aircraft's registration when it was
    recorded (:meth:`RegistrationHistory.valid_at`).
    The file is opened read-only, by its path under ``directory`` only."""
    if not staged.path.resolve().is_relative_to(directory.resolve()):
        raise RuntimeError("a staged upload must lie under the staging directory")
    try:
        file_format = detect_file_format(staged.path, mapping)
    except UnknownFormatError as exc:
        raise Problem(415, "Unsupported flight-data format", str(exc), "unsupported-format") from None
    except FlightDataError as exc:
        raise Problem(422, "Unreadable flight-data file", str(exc), "malformed-flight-file") from None
    try:
        header = read_flight_header(staged.path, limits=limits, mapping=mapping)
        summary = summarise_flight(header)
    except FlightDataError as exc:
        raise Problem(422, "Unreadable flight-data file", f"{file_format}: {exc}", "malformed-flight-file") from None
    if not summary.parameters:
        raise Problem(
            422, "Unreadable flight-data file", f"{file_format}: no parameters recorded", "malformed-flight-file"
        )
    if summary.recorded_start is not None and summary.recorded_start > utcnow() + CLOCK_SKEW:
        detail = f"{file_format}: the recording starts in the future ({summary.recorded_start.isoformat()})"
        raise Problem(422, "Unreadable flight-data file", detail, "malformed-flight-file")
    # every tail number the file records must be the aircraft's when it was recorded (a file naming two aircraft
    # confirms neither)
    valid = registrations.valid_at(summary.recorded_start)
    recorded = next(
        (t for t in recorded_tail_numbers(header.attributes) if not any(same_registration(t, r) for r in valid)),
        None,
    )
    if recorded is not None:
        when = "" if summary.recorded_start is None else f" on {summary.recorded_start.date().isoformat()}"
        held = " or ".join(map(repr, valid))
        raise Problem(
            422,
            "Tail number mismatch",
            f"the file was recorded on {recorded!r}, not on the aircraft it was uploaded for, registered {held}{when}",
            "tail-number-mismatch",
            recorded_tail_number=recorded,
            registration=valid[0],
        )
    return file_format, summary


def _requeue_failed(
    session: Session,
    flight: Flight,
    staged: StagedFile,
    storage_dir: Path,
    limits: ReadLimits,
    registrations: RegistrationHistory,
) -> ProcessingJob | None:
    """A failed flight's file sent again is processed again (once the cause is fixed, e.g. a reader
    that now reads it): its processing job is queued anew, if the file now passes the upload check."""
    if flight.status != "failed":
        return None
    mapping = operator_mapping(session, flight.operator_id)
    session.commit()  # no database connection is held while the file is checked
    check_flight_file(staged, staging_dir(storage_dir), limits, registrations, mapping)
    session.get_one(FlightFile, flight.flight_file_id).structure_check_version = STRUCTURE_CHECK_VERSION
    job = queue_flight_job(session, flight.id)
    session.commit()
    session.refresh(flight)
    return job


def register_upload(
    session: Session,
    operator_id: int,
    aircraft_id: int,
    registrations: RegistrationHistory,
    uploaded_by_key_id: int | None,
    staged: StagedFile,
    storage_dir: Path,
    limits: ReadLimits,
) -> tuple[Flight, ProcessingJob | None]:
    """Turn a staged upload into flight file + flight + queued processing job, in one transaction.

    ``registrations`` are the aircraft's (a file recording another tail number is refused, 422).
    Idempotent by content: a file the operator already sent returns the existing flight and no
    job (also when two identical uploads race: the unique (operator, sha256) decides), unless
    that flight failed: then it is queued again (a re-upload reprocesses it). The staged temp
    file is always consumed (moved into storage or deleted); a file moved into storage whose rows
    were not committed is removed again.
    """
    moved: StoredFile | None = None
    try:
        known = _flight_of_file(session, operator_id, staged.sha256)
        if known is not None:
            flight = _existing(known, aircraft_id)
            return flight, _requeue_failed(session, flight, staged, storage_dir, limits, registrations)
        mapping = operator_mapping(session, operator_id)
        session.commit()  # no database connection is held while the file is checked
        file_format, _ = check_flight_file(staged, staging_dir(storage_dir), limits, registrations, mapping)
        relative = storage_path(operator_id, staged.sha256, file_format)
        target = storage_dir / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        with directory_lock(target.parent):
            os.replace(staged.path, target)
            moved = StoredFile(relative, target, os.stat(target).st_ino)
        flight_file = FlightFile(
            operator_id=operator_id,
            sha256=staged.sha256,
            size_bytes=staged.size_bytes,
            original_filename=staged.original_filename,
            content_type=staged.content_type,
            detected_format=file_format,
            storage_path=relative,
            uploaded_by_key_id=uploaded_by_key_id,
            structure_check_version=STRUCTURE_CHECK_VERSION,
        )
        flight = Flight(operator_id=operator_id, aircraft_id=aircraft_id, status="received")
        job = ProcessingJob(kind=PROCESS_FLIGHT, status="queued")
        session.add(flight_file)
        session.flush()
        flight.flight_file_id = flight_file.id
        session.add(flight)
        session.flush()
        job.flight_id = flight.id
        session.add(job)
        session.commit()
        return flight, job
    except IntegrityError:
        session.rollback()
        known = _flight_of_file(session, operator_id, staged.sha256)
        if known is None:
            _discard_unreferenced(session, moved)
            raise
        return _existing(known, aircraft_id), None
    except BaseException:
        session.rollback()
        _discard_unreferenced(session, moved)
        raise
    finally:
        staged.path.unlink(missing_ok=True)


def reprocess(session: Session, operator_id: int, flight_id: int) -> tuple[Flight, ProcessingJob | None]:
    """Queue one of the operator's flights for processing again (committed); no job if it is queued or running."""
    flight = get_flight(session, operator_id, flight_id)
    job = queue_flight_job(session, flight.id)
    session.commit()
    session.refresh(flight)
    return flight, job


@dataclass(frozen=True)
class StoredFile:
    """A file this upload moved into storage: its storage path, absolute path and inode."""

    relative: str
    path: Path
    inode: int


@contextmanager
def directory_lock(directory: Path) -> Iterator[None]:
    """An exclusive lock, across the API's processes, on storing or removing files in a storage directory
    (``<operator>/<sha[:2]>``: ``flock`` on the directory itself, so no lock file is left behind)."""
    fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def _discard_unreferenced(session: Session, moved: StoredFile | None) -> None:
    """Remove a file this upload stored if no committed row references it (its transaction failed).

    Kept when another upload of the same content has replaced it since (a different inode), and when
    the database cannot be asked (logged): a stored file is only ever removed when known unreferenced.
    The check and the removal hold the directory's lock, which a concurrent upload of the same content
    takes to move its file into place: its file is never the one removed.
    """
    if moved is None:
        return
    with directory_lock(moved.path.parent):
        try:
            referenced = session.scalar(select(FlightFile.id).where(FlightFile.storage_path == moved.relative).limit(1))
        except SQLAlchemyError:
            log.warning("could not check whether %s is referenced; kept", moved.path, exc_info=True)
            return
        try:
            if referenced is None and os.stat(moved.path).st_ino == moved.inode:
                moved.path.unlink()
        except FileNotFoundError:
            pass


def check_storage(
    session: Session, operator_id: int, size_bytes: int, storage_dir: Path, settings: Settings, written: bool
) -> None:
    """507 if ``size_bytes`` more would take the operator past its storage quota, or leave less free
    disk than the reserve (``written``: the bytes are already on that disk, in the staging file)."""
    quota = settings.storage_quota_bytes
    if quota:
        stored = int(  # PostgreSQL sums BIGINT as NUMERIC
            session.execute(
                select(func.coalesce(func.sum(FlightFile.size_bytes), 0)).where(FlightFile.operator_id == operator_id)
            ).scalar_one()
        )
        if stored + size_bytes > quota:
            raise Problem(
                507,
                "Insufficient Storage",
                f"the operator's flight files would exceed its storage quota of {quota} bytes ({stored} stored)",
                "storage-quota-exceeded",
                storage_quota_bytes=quota,
                stored_bytes=stored,
            )
    storage_dir.mkdir(parents=True, exist_ok=True)
    free = shutil.disk_usage(storage_dir).free - (0 if written else size_bytes)
    if free < settings.min_free_disk_bytes:
        log.warning("upload refused: %d bytes free in %s, reserve %d", free, storage_dir, settings.min_free_disk_bytes)
        raise Problem(
            507,
            "Insufficient Storage",
            "the server is short of disk space for flight files; try again later",
            "storage-full",
            headers={"Retry-After": "600"},
        )


def sweep_stale_uploads(directory: Path, older_than_s: float) -> int:
    """Delete ``upload-*.part`` files in the staging ``directory`` not written for ``older_than_s`` seconds
    (left by a process that died mid-upload; a live upload writes at least once per body idle timeout).
    Returns how many were removed."""
    cutoff = time.time() - older_than_s
    removed = 0
    for part in directory.glob("upload-*.part"):
        try:
            if part.stat().st_mtime < cutoff:
                part.unlink()
                removed += 1
        except FileNotFoundError:
            continue
    if removed:
        log.info("removed %d stale partial upload(s) from %s", removed, directory)
    return removed


def flight_query(operator_id: int, aircraft_id: int | None = None, status: str | None = None) -> Select[Flight]:
    """The operator's flights, optionally filtered, oldest first."""
    stmt = select(Flight).where(Flight.operator_id == operator_id)
    stmt = where_equal(stmt, (Flight.aircraft_id, aircraft_id), (Flight.status, status))
    return stmt.order_by(Flight.id)


def get_flight(session: Session, operator_id: int, flight_id: int, uploaded_by_key_id: int | None = None) -> Flight:
    """One of the operator's flights (404 otherwise); with ``uploaded_by_key_id``, only one that key uploaded."""
    flight = get_owned(session, Flight, operator_id, flight_id, "flight")
    if uploaded_by_key_id is not None:
        flight_file = session.get_one(FlightFile, flight.flight_file_id)
        if flight_file.uploaded_by_key_id != uploaded_by_key_id:
            raise not_found("flight", flight_id)
    return flight


def flight_file_and_jobs(session: Session, flight: Flight) -> tuple[FlightFile, list[ProcessingJob]]:
    """The raw file of a flight and its processing jobs (oldest first)."""
    jobs = session.scalars(
        select(ProcessingJob).where(ProcessingJob.flight_id == flight.id).order_by(ProcessingJob.id)
    ).all()
    return session.get_one(FlightFile, flight.flight_file_id), list(jobs)
