"""Response bodies of the flight API."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from app.processing.schemas import FlightProcessing
from app.vocabulary import FlightStatus, JobStatus


class _Output(BaseModel):
    model_config = ConfigDict(from_attributes=True)


class FlightFileRead(_Output):
    sha256: str
    size_bytes: int
    original_filename: str
    content_type: str
    detected_format: str
    received_at: datetime


class ProcessingJobRead(_Output):
    id: int = Field(description="The job, as ``GET /v1/processing-jobs/{id}`` reads it.")
    kind: str
    status: JobStatus
    attempts: int
    error: str | None
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None


class FlightRead(_Output):
    """A flight and its processing state; ``parameters``/``sample_rates``/``duration_s`` once processed."""

    id: int
    aircraft_id: int
    status: FlightStatus
    parameters: list[str] | None
    sample_rates: dict[str, float] | None
    duration_s: float | None
    recorded_start: datetime | None
    file_attributes: dict[str, Any] | None
    error: str | None
    created_at: datetime
    updated_at: datetime


class FlightDetail(FlightRead):
    file: FlightFileRead
    jobs: list[ProcessingJobRead]
    processing: FlightProcessing | None


class UploadAccepted(BaseModel):
    """Answer to an upload: the flight it created (202) or, for a file already received, the existing one (200)."""

    flight_id: int
    status: FlightStatus
    status_url: str
    duplicate: bool
