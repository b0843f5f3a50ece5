"""Raw QAR uploads and the flights they hold (processing jobs: :mod:`app.processing.tables`)."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import JSON, BigInteger, CheckConstraint, ForeignKey, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, UTCDateTime, one_of, utcnow
from app.vocabulary import FlightStatus


class FlightFile(Base):
    """A raw uploaded file, content-addressed: one row per (operator, sha256).

    ``structure_check_version``: the rules of the upload's structure check it passed
    (:data:`models.flight_data.hdf5.STRUCTURE_CHECK_VERSION`), so the worker does not walk it again;
    null for a file stored without that check (before migration 0013): the worker checks it."""

    __tablename__ = "flight_files"
    __table_args__ = (
        UniqueConstraint("operator_id", "sha256"),
        CheckConstraint("size_bytes >= 0", name="size_bytes_non_negative"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    operator_id: Mapped[int] = mapped_column(ForeignKey("operators.id", ondelete="CASCADE"))
    sha256: Mapped[str] = mapped_column(String(64))
    size_bytes: Mapped[int] = mapped_column(BigInteger)
    original_filename: Mapped[str] = mapped_column(String(255), default="")
    content_type: Mapped[str] = mapped_column(String(255), default="")
    detected_format: Mapped[str] = mapped_column(String(16))
    storage_path: Mapped[str] = mapped_column(String(500))
    uploaded_by_key_id: Mapped[int | None] = mapped_column(ForeignKey("api_keys.id", ondelete="SET NULL"))
    received_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
    structure_check_version: Mapped[int | None]


class Flight(Base):
    """One recorded flight of an aircraft; filled in by the ingest job."""

    __tablename__ = "flights"
    __table_args__ = (CheckConstraint(one_of("status", FlightStatus), name="status"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    operator_id: Mapped[int] = mapped_column(ForeignKey("operators.id", ondelete="CASCADE"), index=True)
    aircraft_id: Mapped[int] = mapped_column(ForeignKey("aircraft.id", ondelete="CASCADE"), index=True)
    flight_file_id: Mapped[int] = mapped_column(ForeignKey("flight_files.id", ondelete="CASCADE"), unique=True)
    status: Mapped[str] = mapped_column(String(16), default=FlightStatus.RECEIVED)
    parameters: Mapped[list[str] | None] = mapped_column(JSON)
    sample_rates: Mapped[dict[str, float] | None] = mapped_column(JSON)
    duration_s: Mapped[float | None]
    recorded_start: Mapped[datetime | None] = mapped_column(UTCDateTime)
    file_attributes: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    error: Mapped[str | None] = mapped_column(Text)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow, onupdate=utcnow)
