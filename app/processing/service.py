"""The processing chain as job steps, and scheduling jobs.

``process_flight`` (one job per flight): decode the stored file once, observe its landings
(or reuse the cached observation), then in the one transaction that closes the job under its
fenced claim: the flight summary, the observation, and for every landing and main gear the
component the log card had installed there at touchdown, whose accumulation is brought up to
date (:func:`app.processing.fatigue.sync_component`).

``recompute_fatigue`` (a component, or every component of an operator): the same accumulation
from the cached observations, after a log-card entry or for a new model version.
"""

from __future__ import annotations

import logging
from datetime import timedelta
from typing import Any

from sqlalchemy import delete, select, update
from sqlalchemy.orm import Session, defer, sessionmaker

from app.config import get_settings
from app.db import rows_matched, utcnow
from app.fatigue.service import refresh_read_summaries
from app.fatigue.tables import DamageContribution
from app.fleet.service import installation_in_force, lock_rows
from app.fleet.tables import Aircraft, Component, GearPosition, LogCardEntry
from app.flights.service import get_flight, read_limits
from app.flights.tables import Flight, FlightFile
from app.mappings.service import operator_mapping
from app.processing.engine import Versions, current_versions, read_loads
from app.processing.fatigue import SyncOutcome, sync_component
from app.processing.hard_landing import HardLandingCriteria
from app.processing.jobs import Claim, JobSteps
from app.processing.observation import (
    FlightInputs,
    FlightOutcome,
    find_observation,
    process_file,
    record_observation,
)
from app.processing.queue import dispatch_job
from app.processing.scheduling import queue_flight_job, queue_job_of_flight, queue_recompute
from app.processing.schemas import FlightProcessing, GearLanding, GearLoadSeries, LandingLoads, LandingRead
from app.processing.tables import (
    PROCESS_FLIGHT,
    RECOMPUTE_FATIGUE,
    UNCERTAINTY_BAND,
    FlightObservation,
    ObservedGearLoads,
    ObservedLanding,
    ProcessingJob,
    WorkerHeartbeat,
)
from app.tenancy import not_found
from app.uncertainty.service import (
    band_config,
    flights_without_band,
    gear_landing_band,
    landing_bands,
    refresh_component_bands,
)
from models.flight_data.hdf5 import STRUCTURE_CHECK_VERSION

log = logging.getLogger(__name__)

MAIN_GEARS = ("MLG-L", "MLG-R")


def sync(session: Session, component_ids: set[int], versions: Versions) -> list[SyncOutcome]:
    """:func:`sync_component` for each component, in id order (the lock order), then the read summaries."""
    settings = get_settings()
    outcomes = [
        sync_component(
            session,
            component_id,
            versions,
            settings.resolved_storage_dir,
            settings.scatter_factor,
            settings.damage_rate_window,
        )
        for component_id in sorted(component_ids)
    ]
    refresh_read_summaries(session, component_ids, versions.model_version)
    return outcomes


# ---------------------------------------------------------------- process_flight


def load_flight(session: Session, claim: Claim) -> FlightInputs:
    """The flight's stored file, the operator's parameter mapping and whether its observation is cached;
    marks the flight ``processing``."""
    settings = get_settings()
    row = session.execute(
        select(FlightFile.storage_path, FlightFile.structure_check_version, Flight.id, Flight.operator_id)
        .join(Flight, Flight.flight_file_id == FlightFile.id)
        .where(Flight.id == claim.flight_id)
    ).one()
    session.execute(update(Flight).where(Flight.id == claim.flight_id).values(status="processing", error=None))
    versions = current_versions()
    return FlightInputs(
        path=settings.resolved_storage_dir / row.storage_path,
        operator_id=row.operator_id,
        storage_dir=settings.resolved_storage_dir,
        limits=read_limits(settings),
        mapping=operator_mapping(session, row.operator_id),
        versions=versions,
        cached=find_observation(session, row.id, versions) is not None,
        structure_checked=row.structure_check_version == STRUCTURE_CHECK_VERSION,
    )


def components_of_landings(session: Session, aircraft_id: int, landings: list[ObservedLanding]) -> set[int]:
    """Components the log card had fitted at the main-gear positions at each landing's touchdown."""
    positions = session.scalars(
        select(GearPosition).where(GearPosition.aircraft_id == aircraft_id, GearPosition.position.in_(MAIN_GEARS))
    ).all()
    fitted = (installation_in_force(session, p.id, landing.touchdown_at) for landing in landings for p in positions)
    return {entry.component_id for entry in fitted if entry is not None}


def record_flight(session: Session, claim: Claim, outcome: FlightOutcome) -> None:
    """Summary, observation (unless cached) and the damage of every component it touches, in one transaction."""
    flight = session.get_one(Flight, claim.flight_id)
    summary = outcome.summary
    versions = current_versions()
    observation = find_observation(session, flight.id, versions)
    if observation is None:
        if outcome.observation is None:
            raise RuntimeError("cached observation vanished")
        criteria = HardLandingCriteria.from_overrides(get_settings().hard_landing)
        observation = record_observation(
            session, flight.id, flight.aircraft_id, summary.recorded_start, outcome.observation, versions, criteria
        )
    landings = list(
        session.scalars(select(ObservedLanding).where(ObservedLanding.observation_id == observation.id)).all()
    )
    # the log card is read under the aircraft's row lock, which a log-card entry takes: an entry committed after
    # this read (and the recompute it queues) would not see this flight's landings, nor this sync the entry
    lock_rows(session, Aircraft, [flight.aircraft_id])
    sync(session, components_of_landings(session, flight.aircraft_id, landings), versions)
    if landings and band_config(versions) is not None:  # published once this commits (worker.tasks)
        queue_job_of_flight(session, flight.id, UNCERTAINTY_BAND)
    flight.status = "processed"
    flight.error = None
    flight.parameters = summary.parameters
    flight.sample_rates = summary.sample_rates
    flight.duration_s = summary.duration_s
    flight.recorded_start = summary.recorded_start
    flight.file_attributes = summary.file_attributes


def record_flight_failure(session: Session, claim: Claim, error: str) -> None:
    """Mark the flight ``failed`` with the reason (kept; ``POST /v1/flights/{id}/reprocess`` retries it)."""
    session.execute(update(Flight).where(Flight.id == claim.flight_id).values(status="failed", error=error))


def flight_digest(outcome: FlightOutcome) -> dict[str, Any]:
    """Job result: a digest (the details live on the flight and its observation)."""
    return {
        "parameter_count": len(outcome.summary.parameters),
        "duration_s": outcome.summary.duration_s,
        "observation": "cached" if outcome.observation is None else "observed",
        "landings": None if outcome.observation is None else len(outcome.observation.landings),
    }


PROCESS_FLIGHT_STEPS: JobSteps[FlightInputs, FlightOutcome] = JobSteps(
    kind=PROCESS_FLIGHT,
    load=load_flight,
    compute=process_file,
    record=record_flight,
    record_failure=record_flight_failure,
    summarise=flight_digest,
)


# ---------------------------------------------------------------- recompute_fatigue


def load_components(session: Session, claim: Claim) -> list[int]:
    """The job's component, or every component of its operator."""
    if claim.component_id is not None:
        return [claim.component_id]
    return list(session.scalars(select(Component.id).where(Component.operator_id == claim.operator_id)).all())


def record_recompute(session: Session, claim: Claim, component_ids: list[int]) -> None:
    """Bring every component's accumulation, and its band, up to date under the versions in force (a log-card
    entry or a new model moves landings between components: their bands follow)."""
    versions = current_versions()
    sync(session, set(component_ids), versions)
    refresh_component_bands(session, component_ids, versions)


def recompute_digest(component_ids: list[int]) -> dict[str, Any]:
    return {"components": len(component_ids)}


RECOMPUTE_STEPS: JobSteps[list[int], list[int]] = JobSteps(
    kind=RECOMPUTE_FATIGUE,
    load=load_components,
    compute=lambda ids: ids,
    record=record_recompute,
    record_failure=lambda session, claim, error: None,
    summarise=recompute_digest,
)


# ---------------------------------------------------------------- scheduling


def components_affected_by_entry(session: Session, entry: LogCardEntry) -> set[int]:
    """Components whose attributed landings or cycles since new a new log-card entry may change: its own,
    and every component with an entry on the aircraft it (or the entry it supersedes) names (the entry's
    aircraft-cycle reading counts for every component fitted there)."""
    aircraft = {entry.aircraft_id}
    if entry.supersedes_id is not None:
        replaced = session.get_one(LogCardEntry, entry.supersedes_id)
        aircraft.add(replaced.aircraft_id)
    others = session.scalars(
        select(LogCardEntry.component_id).where(LogCardEntry.aircraft_id.in_(aircraft)).distinct()
    ).all()
    return {entry.component_id, *others}


# ---------------------------------------------------------------- reading


def get_job(session: Session, operator_id: int, job_id: int) -> ProcessingJob:
    """One of the operator's jobs (through its flight, component or operator; 404 otherwise)."""
    job = session.get(ProcessingJob, job_id)
    if job is None:
        raise not_found("processing job", job_id)
    if job.flight_id is not None:
        owner = session.scalar(select(Flight.operator_id).where(Flight.id == job.flight_id))
    elif job.component_id is not None:
        owner = session.scalar(select(Component.operator_id).where(Component.id == job.component_id))
    else:
        owner = job.operator_id
    if owner != operator_id:
        raise not_found("processing job", job_id)
    return job


def flight_processing(session: Session, flight: Flight) -> FlightProcessing | None:
    """The flight's observation under the versions in force, its landings and damage per component."""
    versions = current_versions()
    observation = find_observation(session, flight.id, versions)
    if observation is None:
        return None
    file_sha256 = session.scalar(select(FlightFile.sha256).where(FlightFile.id == flight.flight_file_id))
    landings = session.scalars(
        select(ObservedLanding)
        .where(ObservedLanding.observation_id == observation.id)
        .order_by(ObservedLanding.landing_index)
    ).all()
    gear_rows = session.scalars(
        select(ObservedGearLoads)
        .where(ObservedGearLoads.landing_id.in_([landing.id for landing in landings]))
        .order_by(ObservedGearLoads.position)
    ).all()
    bands = landing_bands(session, flight.id, versions)
    contributions = {
        (c.landing_id, c.position): c
        for c in session.scalars(
            select(DamageContribution)
            .where(
                DamageContribution.flight_id == flight.id, DamageContribution.model_version == versions.model_version
            )
            .options(defer(DamageContribution.checkpoint))
        )
    }

    def gear(row: ObservedGearLoads) -> GearLanding:
        counted = contributions.get((row.landing_id, row.position))
        return GearLanding(
            position=row.position,
            peaks=row.peaks,
            n_samples=row.n_samples,
            component_id=counted.component_id if counted else None,
            damage_increment=counted.damage_increment if counted else None,
            fatigue_index_after=counted.fatigue_index if counted else None,
            band=gear_landing_band(
                bands.get((row.landing_id, row.position)), counted.damage_increment if counted else None
            ),
        )

    return FlightProcessing(
        observer_version=observation.observer_version,
        aircraft_sha256=observation.aircraft_sha256,
        file_sha256=file_sha256 or "",
        channels_used=observation.channels_used,
        quality=observation.quality,
        landings=[
            LandingRead(
                landing_index=landing.landing_index,
                touchdown_at=landing.touchdown_at,
                touchdown_time_s=landing.touchdown_time_s,
                bounced=landing.bounced,
                sink_speed=landing.sink_speed,
                normal_load_factor=landing.normal_load_factor,
                gross_weight=landing.gross_weight,
                hard_landing=landing.hard_landing,
                hard_landing_checks=landing.hard_landing_checks,
                gears=[gear(row) for row in gear_rows if row.landing_id == landing.id],
            )
            for landing in landings
        ],
    )


def landing_loads(session: Session, operator_id: int, flight_id: int, landing_index: int) -> LandingLoads:
    """The stored axle loads of one landing of one of the operator's flights (404 otherwise)."""
    flight = get_flight(session, operator_id, flight_id)
    observation = find_observation(session, flight.id, current_versions())
    landing = (
        session.scalars(
            select(ObservedLanding).where(
                ObservedLanding.observation_id == observation.id, ObservedLanding.landing_index == landing_index
            )
        ).one_or_none()
        if observation is not None
        else None
    )
    if landing is None:
        raise not_found(f"landing of flight {flight_id}", landing_index)
    storage = get_settings().resolved_storage_dir
    gears = []
    for row in session.scalars(
        select(ObservedGearLoads).where(ObservedGearLoads.landing_id == landing.id).order_by(ObservedGearLoads.position)
    ):
        loads = read_loads(storage, row.storage_path)
        if row.time_path is None:  # only observer-1.0 rows, which no longer match the versions in force
            raise RuntimeError(f"gear loads {row.id} were stored without their sample times")
        times = read_loads(storage, row.time_path)
        columns = dict(zip(("Fx", "Fy", "Fz", "Mx", "My", "Mz"), loads.T.tolist()))
        gears.append(GearLoadSeries(position=row.position, time_s=times.tolist(), **columns))
    return LandingLoads(
        flight_id=flight.id, landing_index=landing.landing_index, touchdown_time_s=landing.touchdown_time_s, gears=gears
    )


def flight_job(session: Session, flight_id: int) -> ProcessingJob:
    """The processing job of a flight."""
    return session.scalars(
        select(ProcessingJob).where(ProcessingJob.flight_id == flight_id, ProcessingJob.kind == PROCESS_FLIGHT)
    ).one()


def recompute(
    session: Session, operator_id: int, component_id: int | None
) -> tuple[ProcessingJob, list[ProcessingJob]]:
    """Queue (committed) and publish a recompute job, a process job for every processed flight of the operator
    without an observation under the versions in force (a new observer or aircraft definition) and, with bands
    on, a band job for every processed flight without a band under them."""
    versions = current_versions()
    current = select(FlightObservation.flight_id).where(
        FlightObservation.observer_version == versions.observer_version,
        FlightObservation.aircraft_sha256 == versions.aircraft_sha256,
    )
    stale = select(Flight.id).where(
        Flight.operator_id == operator_id, Flight.status == "processed", Flight.id.not_in(current)
    )
    flight_jobs = [job for flight_id in session.scalars(stale).all() if (job := queue_flight_job(session, flight_id))]
    band_jobs = [  # a new fatigue model or sample count: the observations stay, the bands are new
        job
        for flight_id in flights_without_band(session, operator_id, versions)
        if (job := queue_job_of_flight(session, flight_id, UNCERTAINTY_BAND))
    ]
    job = queue_recompute(session, operator_id, component_id)
    session.commit()
    for queued in [*flight_jobs, job, *band_jobs]:
        dispatch_job(queued.id, queued.kind)
    session.refresh(job)
    return job, flight_jobs


def recompute_after_log_card_entry(session: Session, operator_id: int, entry: LogCardEntry) -> list[int]:
    """Queue and publish a recompute job for each component the entry may re-attribute landings of; the commit
    also commits the entry if the caller has not yet (so an entry never stands without its recomputes)."""
    jobs = [queue_recompute(session, operator_id, c) for c in sorted(components_affected_by_entry(session, entry))]
    session.commit()
    for job in jobs:
        dispatch_job(job.id, job.kind)
    return [job.id for job in jobs]


# ---------------------------------------------------------------- worker nodes


def record_worker_seen(sessions: sessionmaker[Session], hostname: str) -> None:
    """Upsert the node's ``worker_heartbeats`` row with the current time."""
    now = utcnow()
    with sessions() as session:
        seen = rows_matched(
            session, update(WorkerHeartbeat).where(WorkerHeartbeat.hostname == hostname).values(seen_at=now)
        )
        if seen == 0:
            session.add(WorkerHeartbeat(hostname=hostname, started_at=now, seen_at=now))
        session.commit()


def forget_worker(sessions: sessionmaker[Session], hostname: str) -> None:
    """Remove a node that shuts down cleanly (it no longer consumes)."""
    with sessions() as session:
        session.execute(delete(WorkerHeartbeat).where(WorkerHeartbeat.hostname == hostname))
        session.commit()


def workers_seen(session: Session, within_s: float) -> list[WorkerHeartbeat]:
    """Worker nodes seen within the last ``within_s`` seconds."""
    since = utcnow() - timedelta(seconds=within_s)
    return list(session.scalars(select(WorkerHeartbeat).where(WorkerHeartbeat.seen_at >= since)).all())
