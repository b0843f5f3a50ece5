"""Fixtures for worker tests: a flight with a stored file and a queued processing job, made directly in the database."""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy.orm import Session

from app.fleet.tables import Aircraft
from app.flights.tables import Flight, FlightFile
from app.processing.tables import PROCESS_FLIGHT, ProcessingJob
from models.flight_data import FlightData, Parameter, write_csv


def sample_flight() -> FlightData:
    """20 s of 50 Hz normal acceleration and 10 Hz pitch, with a recording start."""
    t50 = np.arange(1000) / 50.0
    return FlightData(
        parameters={
            "Acceleration Normal": Parameter("Acceleration Normal", 1.0 + 0.01 * np.sin(t50), 50.0, units="g"),
            "Pitch": Parameter("Pitch", np.linspace(0.0, 5.0, 200), 10.0, units="deg"),
        },
        attributes={"tailmark": "D-AGLA", "start_datetime": "2026-03-01T10:15:00+00:00"},
    )


@pytest.fixture
def queued_job(settings, db_session: Session, operator_factory) -> Callable[[bytes], ProcessingJob]:
    """``queued_job(content) -> ProcessingJob``: stores ``content`` as a flight file of a new flight."""
    operator = operator_factory()
    aircraft = Aircraft(operator_id=operator.id, registration="D-AGLA", msn="1234", aircraft_type="A320")
    db_session.add(aircraft)
    db_session.flush()

    def make(content: bytes) -> ProcessingJob:
        sha256 = hashlib.sha256(content).hexdigest()
        storage = settings.resolved_storage_dir
        storage.mkdir(parents=True, exist_ok=True)
        (storage / sha256).write_bytes(content)
        file = FlightFile(
            operator_id=operator.id, sha256=sha256, size_bytes=len(content), detected_format="csv", storage_path=sha256
        )
        db_session.add(file)
        db_session.flush()
        flight = Flight(operator_id=operator.id, aircraft_id=aircraft.id, flight_file_id=file.id)
        db_session.add(flight)
        db_session.flush()
        job = ProcessingJob(flight_id=flight.id, kind=PROCESS_FLIGHT)
        db_session.add(job)
        db_session.commit()
        return job

    return make


@pytest.fixture
def sample_csv(tmp_path: Path) -> bytes:
    """Bytes of :func:`sample_flight` as gearlife-qar-csv."""
    path = tmp_path / "sample.csv"
    write_csv(sample_flight(), path)
    return path.read_bytes()
