"""Processing jobs, worker heartbeats and the cached loads-observer output per flight.

The observer stage is cached apart from fatigue: :class:`FlightObservation` is unique per flight
(hence per file hash) × observer version × aircraft-definition hash, its landings and their
per-gear axle loads (stored as files) are reused whenever fatigue is recomputed (a late flight,
a log-card correction, a new fatigue model), so only a new observer version re-runs the observer.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import JSON, CheckConstraint, ForeignKey, Index, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, UTCDateTime, one_of, utcnow
from app.vocabulary import JobStatus

#: a flight's job: decode the file, observe the loads, attribute and accumulate damage
PROCESS_FLIGHT = "process_flight"
#: a component's (or the fleet's) job: recompute fatigue from the cached observations
RECOMPUTE_FATIGUE = "recompute_fatigue"
#: a processed flight's low-priority job: Monte Carlo load and damage bands (app.uncertainty)
UNCERTAINTY_BAND = "uncertainty_band"
JOB_KINDS = (PROCESS_FLIGHT, RECOMPUTE_FATIGUE, UNCERTAINTY_BAND)


class ProcessingJob(Base):
    """A unit of background work; state lives here, not in Redis.

    ``process_flight`` and ``uncertainty_band`` jobs have a ``flight_id`` (one of each per flight);
    ``recompute_fatigue`` jobs a
    ``component_id``, or neither for the whole operator (``operator_id``).
    """

    __tablename__ = "processing_jobs"
    __table_args__ = (
        UniqueConstraint("flight_id", "kind"),
        CheckConstraint(one_of("status", JobStatus), name="status"),
        CheckConstraint(one_of("kind", JOB_KINDS), name="kind"),
        CheckConstraint("attempts >= 0", name="attempts_non_negative"),
        Index("ix_processing_jobs_status_kind", "status", "kind"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    flight_id: Mapped[int | None] = mapped_column(ForeignKey("flights.id", ondelete="CASCADE"))
    component_id: Mapped[int | None] = mapped_column(ForeignKey("components.id", ondelete="CASCADE"))
    operator_id: Mapped[int | None] = mapped_column(ForeignKey("operators.id", ondelete="CASCADE"))
    kind: Mapped[str] = mapped_column(String(32))
    status: Mapped[str] = mapped_column(String(16), default=JobStatus.QUEUED)
    attempts: Mapped[int] = mapped_column(default=0)
    celery_task_id: Mapped[str | None] = mapped_column(String(64))
    error: Mapped[str | None] = mapped_column(Text)
    result: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
    #: last publish by the app, or last re-send claimed by a sweep; NULL until a first publish succeeds
    dispatched_at: Mapped[datetime | None] = mapped_column(UTCDateTime)
    started_at: Mapped[datetime | None] = mapped_column(UTCDateTime)
    #: refreshed by the running worker every few seconds; a stale heartbeat means the worker died
    heartbeat_at: Mapped[datetime | None] = mapped_column(UTCDateTime)
    finished_at: Mapped[datetime | None] = mapped_column(UTCDateTime)


class WorkerHeartbeat(Base):
    """A worker node consuming the queue, seen at ``seen_at`` (refreshed by its sweeper thread)."""

    __tablename__ = "worker_heartbeats"

    hostname: Mapped[str] = mapped_column(String(255), primary_key=True)
    started_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
    seen_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class FlightObservation(Base):
    """The loads observer's output for one flight file under one observer version and aircraft definition."""

    __tablename__ = "flight_observations"
    __table_args__ = (UniqueConstraint("flight_id", "observer_version", "aircraft_sha256"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    flight_id: Mapped[int] = mapped_column(ForeignKey("flights.id", ondelete="CASCADE"), index=True)
    observer_version: Mapped[str] = mapped_column(String(64))
    aircraft_sha256: Mapped[str] = mapped_column(String(64))
    channels_used: Mapped[list[str]] = mapped_column(JSON)
    quality: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class ObservedLanding(Base):
    """One landing cycle the observer found in a flight file (a bounce is part of its landing).

    ``touchdown_at`` is the absolute time (recording start + ``touchdown_time_s``): it orders a
    component's damage and decides which component the log card had installed.
    """

    __tablename__ = "observed_landings"
    __table_args__ = (
        UniqueConstraint("observation_id", "landing_index"),
        Index("ix_observed_landings_aircraft_touchdown", "aircraft_id", "touchdown_at"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    observation_id: Mapped[int] = mapped_column(ForeignKey("flight_observations.id", ondelete="CASCADE"))
    flight_id: Mapped[int] = mapped_column(ForeignKey("flights.id", ondelete="CASCADE"), index=True)
    aircraft_id: Mapped[int] = mapped_column(ForeignKey("aircraft.id", ondelete="CASCADE"))
    landing_index: Mapped[int]
    touchdown_time_s: Mapped[float]
    touchdown_at: Mapped[datetime] = mapped_column(UTCDateTime)
    bounced: Mapped[bool]
    sink_speed: Mapped[float]
    normal_load_factor: Mapped[float]
    gross_weight: Mapped[float]
    hard_landing: Mapped[bool]
    #: every hard-landing criterion with its value, threshold and verdict
    hard_landing_checks: Mapped[list[dict[str, Any]]] = mapped_column(JSON)


class ObservedGearLoads(Base):
    """Axle loads (n, 6) of one main gear during one landing, stored as a ``.npy`` file; peaks inline.

    ``time_path`` is the ``.npy`` file of the samples' times, s from the start of the recording (not
    evenly spaced: the observer's output steps with its simulation phases); null only on rows stored by
    observer-1.0, before the times were kept.
    """

    __tablename__ = "observed_gear_loads"
    __table_args__ = (UniqueConstraint("landing_id", "position"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    landing_id: Mapped[int] = mapped_column(ForeignKey("observed_landings.id", ondelete="CASCADE"))
    position: Mapped[str] = mapped_column(String(8))
    storage_path: Mapped[str] = mapped_column(String(500))
    sha256: Mapped[str] = mapped_column(String(64))
    n_samples: Mapped[int]
    time_path: Mapped[str | None] = mapped_column(String(500))
    #: component name -> {"value": signed peak (N or N·m), "time_s": s from file start}
    peaks: Mapped[dict[str, Any]] = mapped_column(JSON)
