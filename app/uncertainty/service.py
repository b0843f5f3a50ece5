"""Monte Carlo load and damage bands of processed flights (issue 9's bands in the service).

A processed flight gets a low-priority ``uncertainty_band`` job (``GEARLIFE_UNCERTAINTY_SAMPLES`` > 0) on
its own queue, consumed by a niced worker, so the primary path never waits for it. The job observes the
flight's file again with ``n`` parameter samples (:func:`models.observer.observe_uncertainty`) and stores per
landing and main gear the per-sample peak loads and the per-sample damage of the landing counted alone
(:class:`app.uncertainty.tables.LandingBand`), then refreshes the band of every component that landing is
counted on (:class:`app.uncertainty.tables.ComponentBand`).

Common random numbers: the draws are seeded by the aircraft-definition hash, so sample ``i`` is the same
parameter set on every flight of every aircraft flown under that definition. A component's band is then the
order statistic over samples of per-sample sums, not a sum of per-landing quantiles.

Composition with the streaming rainflow: the accumulated D_LG is not a sum of per-landing damages (the
residue carries half cycles across flights, and the cycle that closes from one flight's ground load to the
next touchdown belongs to neither). Streaming each sample through its own rainflow would multiply the
component's checkpointed state, the replays of late flights and the storage by ``n``. Instead each sample's
damage is expressed as a ratio to the nominal one over the landings covered,
``q_s = sum_l D_s(l) / sum_l D_0(l)`` with ``D(l)`` the landing counted alone (airborne zero, touchdown,
static ground load: it includes the landing's own ground-air-ground cycle), and the band of the component's
accumulated damage is ``D_LG * band(q)``. It is exact when a parameter deviation scales all of a landing's
cycle damages alike (the Basquin slope makes damage a power of the load scale, and the cross-flight cycles
are made of the same touchdown peaks and ground loads), and it needs, per component, only sums over the
counted landings, so it inherits their exactly-once rules: the band is recomputed from the set of the
component's damage contributions (duplicates, late flights, swaps and corrections already resolved there)
joined to the stored landing bands, never incremented; a landing without a band yet lowers ``coverage``
(covered / counted landings), and the ratio stands for the uncovered ones. FI and the remaining flight
cycles follow from the D_LG bounds (eq. 6, 8; the relative damage rate d does not change with a constant
ratio). Bands are keyed by the model version and the band version (specification, ``n``, seed): a new
observer, aircraft definition, fatigue model or sample count makes a new band, never mixed with the old.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.config import get_settings
from app.fatigue.tables import DamageContribution, FatigueResult
from app.flights.service import read_limits
from app.flights.tables import Flight, FlightFile
from app.mappings.service import operator_mapping
from app.processing.engine import Versions, aircraft_definition, current_versions, fatigue_model
from app.processing.fatigue import lock_components
from app.processing.jobs import Claim, JobSteps
from app.processing.observation import ProcessingInputError, find_observation, observer_channels
from app.processing.queue import dispatch_job
from app.processing.tables import (
    UNCERTAINTY_BAND,
    FlightObservation,
    ObservedGearLoads,
    ObservedLanding,
    ProcessingJob,
)
from app.uncertainty.schemas import Band, FatigueBand, GearLandingBand
from app.uncertainty.tables import ComponentBand, LandingBand
from models.fatigue import remaining_flight_cycles
from models.flight_data import ParameterMapping, ReadLimits, read_flight_file

if TYPE_CHECKING:
    from models.observer import UncertaintySpecification

#: load components whose per-sample peaks are stored
LOAD_COMPONENTS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")


@dataclass(frozen=True)
class BandConfig:
    """The bands in force: ``samples`` draws from the specification, seeded per aircraft definition."""

    samples: int
    specification_path: Path | None
    seed: int
    band_version: str


def band_config(versions: Versions) -> BandConfig | None:
    """The bands in force under ``versions`` (None: ``GEARLIFE_UNCERTAINTY_SAMPLES`` is 0)."""
    settings = get_settings()
    if settings.uncertainty_samples == 0:
        return None
    return _band_config(settings.uncertainty_samples, settings.uncertainty_specification, versions.aircraft_sha256)


@lru_cache
def _band_config(samples: int, path: Path | None, aircraft_sha256: str) -> BandConfig:
    specification = _specification(path)
    seed = int(aircraft_sha256[:15], 16)  # common random numbers: one draw set per aircraft definition
    label = f"{specification.name}-{specification.version}+n{samples}+seed{seed}"
    return BandConfig(samples, path, seed, label)


@lru_cache
def _specification(path: Path | None) -> UncertaintySpecification:
    from models.observer import load_uncertainty_specification

    return load_uncertainty_specification(path)


def band_json(band: Any) -> dict[str, float | None]:
    """A :class:`models.observer.Band` as JSON (NaN as null)."""
    return {name: _finite_or_none(getattr(band, name)) for name in ("p5", "p50", "p95")}


def _finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


# ---------------------------------------------------------------- scheduling


def dispatch_band_of(session: Session, process_job_id: int) -> bool:
    """Publish the queued, never published band job of the flight of process job ``process_job_id`` (after its
    commit); False when there is none or the broker is down (the re-dispatch sweep sends it later)."""
    flight_id = session.scalar(select(ProcessingJob.flight_id).where(ProcessingJob.id == process_job_id))
    job_id = session.scalar(
        select(ProcessingJob.id).where(
            ProcessingJob.flight_id == flight_id,
            ProcessingJob.kind == UNCERTAINTY_BAND,
            ProcessingJob.status == "queued",
            ProcessingJob.dispatched_at.is_(None),
        )
    )
    return job_id is not None and dispatch_job(job_id, UNCERTAINTY_BAND)


def flights_without_band(session: Session, operator_id: int, versions: Versions) -> list[int]:
    """Processed flights of the operator with landings under ``versions`` but no band under the bands in force."""
    config = band_config(versions)
    if config is None:
        return []
    banded = select(LandingBand.flight_id).where(
        LandingBand.model_version == versions.model_version, LandingBand.band_version == config.band_version
    )
    observed = (
        select(ObservedLanding.flight_id)
        .join(FlightObservation, FlightObservation.id == ObservedLanding.observation_id)
        .where(
            FlightObservation.observer_version == versions.observer_version,
            FlightObservation.aircraft_sha256 == versions.aircraft_sha256,
        )
    )
    return list(
        session.scalars(
            select(Flight.id).where(
                Flight.operator_id == operator_id,
                Flight.status == "processed",
                Flight.id.in_(observed),
                Flight.id.not_in(banded),
            )
        ).all()
    )


# ---------------------------------------------------------------- the job


@dataclass(frozen=True)
class GearKey:
    landing_id: int
    landing_index: int
    position: str


@dataclass(frozen=True)
class BandInputs:
    """What the band job loads: the flight's file and mapping, and the gears of its observation without a
    band (empty: nothing to observe)."""

    flight_id: int
    path: Path
    limits: ReadLimits
    mapping: ParameterMapping
    versions: Versions
    config: BandConfig | None
    missing: list[GearKey]
    landings: int


@dataclass(frozen=True)
class GearBandRecord:
    key: GearKey
    samples: int
    failed_samples: int
    nominal_damage: float
    damage: list[float | None]
    peaks: dict[str, list[float | None]]
    peak_bands: dict[str, dict[str, float | None]]
    damage_ratio_band: dict[str, float | None]
    cpu_s: float


def load_band(session: Session, claim: Claim) -> BandInputs:
    """The flight's file and the gears of its current observation that have no band yet."""
    settings = get_settings()
    versions = current_versions()
    config = band_config(versions)
    row = session.execute(
        select(FlightFile.storage_path, Flight.operator_id)
        .join(Flight, Flight.flight_file_id == FlightFile.id)
        .where(Flight.id == claim.flight_id)
    ).one()
    observation = find_observation(session, claim.flight_id or 0, versions)
    missing: list[GearKey] = []
    landings = 0
    if config is not None and observation is not None:
        gears = session.execute(
            select(ObservedLanding.id, ObservedLanding.landing_index, ObservedGearLoads.position)
            .join(ObservedGearLoads, ObservedGearLoads.landing_id == ObservedLanding.id)
            .where(ObservedLanding.observation_id == observation.id)
            .order_by(ObservedLanding.landing_index, ObservedGearLoads.position)
        ).all()
        landings = len({g.landing_index for g in gears})
        banded = landing_bands(session, claim.flight_id or 0, versions)
        missing = [GearKey(g.id, g.landing_index, g.position) for g in gears if (g.id, g.position) not in banded]
    return BandInputs(
        flight_id=claim.flight_id or 0,
        path=settings.resolved_storage_dir / row.storage_path,
        limits=read_limits(settings),
        mapping=operator_mapping(session, row.operator_id),
        versions=versions,
        config=config,
        missing=missing,
        landings=landings,
    )


def compute_band(inputs: BandInputs) -> list[GearBandRecord]:
    """Observe the flight with the configured samples and give each missing gear's per-sample peaks and damage."""
    if inputs.config is None or not inputs.missing:
        return []
    from models.observer import ObserverError, observe_uncertainty, prediction_band

    config = inputs.config
    flight = read_flight_file(inputs.path, limits=inputs.limits, mapping=inputs.mapping, parameters=observer_channels())
    try:
        uncertain = observe_uncertainty(
            flight, aircraft_definition(), _specification(config.specification_path), config.samples, config.seed
        )
    except ObserverError as exc:
        raise ProcessingInputError(str(exc)) from None
    if len(uncertain.nominal.landings) != inputs.landings:
        raise RuntimeError("the band's nominal observation found other landings than the stored observation")
    model = fatigue_model()
    failed = sum(o is None for o in uncertain.observations)
    records = []
    for key in inputs.missing:
        nominal, damage = uncertain.damage_samples(model, key.landing_index, key.position)
        peaks = {c: uncertain.peak_samples(key.landing_index, key.position, c) for c in LOAD_COMPONENTS}
        ratio = damage / nominal if nominal > 0 else np.full_like(damage, math.nan)
        records.append(
            GearBandRecord(
                key=key,
                samples=config.samples,
                failed_samples=failed,
                nominal_damage=nominal,
                damage=[_finite_or_none(v) for v in damage],
                peaks={c: [_finite_or_none(v) for v in values] for c, values in peaks.items()},
                peak_bands={c: band_json(prediction_band(values)) for c, values in peaks.items()},
                damage_ratio_band=band_json(prediction_band(ratio)),
                cpu_s=uncertain.cpu_s,
            )
        )
    return records


def record_band(session: Session, claim: Claim, records: list[GearBandRecord]) -> None:
    """Store the gears' bands (a gear banded meanwhile is kept as it is) and refresh the bands of the
    components the flight's landings are counted on."""
    versions = current_versions()
    config = band_config(versions)
    if config is None:
        return
    stored = landing_bands(session, claim.flight_id or 0, versions)
    for record in records:
        if (record.key.landing_id, record.key.position) in stored:
            continue
        session.add(
            LandingBand(
                landing_id=record.key.landing_id,
                flight_id=claim.flight_id,
                position=record.key.position,
                model_version=versions.model_version,
                band_version=config.band_version,
                samples=record.samples,
                failed_samples=record.failed_samples,
                nominal_damage=record.nominal_damage,
                damage=record.damage,
                peaks=record.peaks,
                peak_bands=record.peak_bands,
                damage_ratio_band=record.damage_ratio_band,
                cpu_s=record.cpu_s,
            )
        )
    session.flush()
    counted_on = (
        select(DamageContribution.component_id)
        .where(
            DamageContribution.flight_id == claim.flight_id, DamageContribution.model_version == versions.model_version
        )
        .distinct()
    )
    # the components are read again once locked: a recompute (a swap, a correction) that committed meanwhile may
    # have moved the flight's landings to another component, whose refresh could not see this job's rows. Then
    # the locks are given back (savepoint) and all taken again in id order, as every writer takes them: locking
    # a lower id after a higher one could deadlock. SQLite: the job already holds the database's write lock.
    wanted = set(session.scalars(counted_on).all())
    postgresql = session.get_bind().dialect.name == "postgresql"
    while True:
        savepoint = session.begin_nested() if postgresql else None
        lock_components(session, sorted(wanted))
        found = set(session.scalars(counted_on).all())
        if found <= wanted:
            break
        if savepoint is not None:
            savepoint.rollback()  # releases the row locks taken since the savepoint
        wanted |= found
    refresh_component_bands(session, wanted, versions)


def band_digest(records: list[GearBandRecord]) -> dict[str, Any]:
    return {"gears_banded": len(records), "samples": records[0].samples if records else 0}


BAND_STEPS: JobSteps[BandInputs, list[GearBandRecord]] = JobSteps(
    kind=UNCERTAINTY_BAND,
    load=load_band,
    compute=compute_band,
    record=record_band,
    record_failure=lambda session, claim, error: None,
    summarise=band_digest,
)

# ---------------------------------------------------------------- component bands


def refresh_component_bands(session: Session, component_ids: Iterable[int], versions: Versions) -> None:
    """Make each component's band equal the function of its counted landings and their landing bands (module
    docstring), under the components' row locks (id order), so a concurrent sync or band job serialises."""
    config = band_config(versions)
    ids = sorted(set(component_ids))
    if config is None or not ids:
        return
    from models.observer import band_coverage, damage_ratio_band

    lock_components(session, ids)
    for component_id in ids:
        counted = session.execute(
            select(DamageContribution.landing_id, LandingBand.nominal_damage, LandingBand.damage)
            .outerjoin(
                LandingBand,
                (LandingBand.landing_id == DamageContribution.landing_id)
                & (LandingBand.position == DamageContribution.position)
                & (LandingBand.model_version == DamageContribution.model_version)
                & (LandingBand.band_version == config.band_version),
            )
            .where(
                DamageContribution.component_id == component_id,
                DamageContribution.model_version == versions.model_version,
            )
        ).all()
        covered = [row for row in counted if row.damage is not None]
        nominal = np.array([row.nominal_damage for row in covered], dtype=float)
        samples = np.array(
            [[math.nan if v is None else v for v in row.damage] for row in covered], dtype=float
        ).reshape(len(covered), config.samples)
        band, ratios = damage_ratio_band(nominal, samples)
        row = session.scalars(
            select(ComponentBand).where(
                ComponentBand.component_id == component_id,
                ComponentBand.model_version == versions.model_version,
                ComponentBand.band_version == config.band_version,
            )
        ).one_or_none()
        if row is None:
            row = ComponentBand(
                component_id=component_id, model_version=versions.model_version, band_version=config.band_version
            )
            session.add(row)
        row.samples = int(ratios.size)
        row.landings_covered = len(covered)
        row.landings_counted = len(counted)
        row.damage_ratios = ratios.tolist()
        row.ratio_p5, row.ratio_p50, row.ratio_p95 = (band_json(band)[k] for k in ("p5", "p50", "p95"))
        row.nominal_coverage = band_coverage(int(ratios.size))
        row.provenance = {**versions.as_json(), "band_version": config.band_version}
    session.flush()


# ---------------------------------------------------------------- reading


def current_band_version() -> str | None:
    """The band version the API shows (None: bands off)."""
    config = band_config(current_versions())
    return None if config is None else config.band_version


def fatigue_band(
    result: FatigueResult | None,
    band: ComponentBand | None,
    imputed_damage: float | None = 0.0,
    cycles_without_data: int = 0,
) -> FatigueBand | None:
    """The component's band from its assessment and band row (None: no band, no landing or no usable sample);
    with the whole-life figures over ``cycles_without_data`` more cycles charged ``imputed_damage`` (None:
    unknown, those figures null)."""
    if result is None or band is None or result.flight_cycles == 0 or band.ratio_p50 is None:
        return None
    ratios = (band.ratio_p5, band.ratio_p50, band.ratio_p95)
    d_lg = [result.d_lg * q if q is not None else None for q in ratios]

    def cycles(damage: float | None, flight_cycles: int) -> float | None:
        if damage is None:
            return None
        life = remaining_flight_cycles(damage, flight_cycles, result.scatter_factor, result.damage_rate)
        return life.remaining_flight_cycles

    def bands(extra_damage: float, extra_cycles: int) -> tuple[Band, Band]:
        damage = [None if d is None else d + extra_damage for d in d_lg]
        fatigue_index = Band(
            **{k: None if d is None else result.scatter_factor * d for k, d in zip(("p5", "p50", "p95"), damage)}
        )
        flight_cycles = result.flight_cycles + extra_cycles
        remaining = Band(  # the P5 of the remaining cycles from the P95 damage
            p5=cycles(damage[2], flight_cycles),
            p50=cycles(damage[1], flight_cycles),
            p95=cycles(damage[0], flight_cycles),
        )
        return fatigue_index, remaining

    fatigue_index, remaining = bands(0.0, 0)
    with_imputed = None if imputed_damage is None else bands(imputed_damage, cycles_without_data)
    return FatigueBand(
        samples=band.samples,
        nominal_coverage=band.nominal_coverage,
        band_version=band.band_version,
        model_version=band.model_version,
        d_lg=Band(p5=d_lg[0], p50=d_lg[1], p95=d_lg[2]),
        fatigue_index=fatigue_index,
        remaining_flight_cycles=remaining,
        damage_ratio=Band(p5=ratios[0], p50=ratios[1], p95=ratios[2]),
        landings_covered=band.landings_covered,
        landings_counted=result.flight_cycles,
        coverage=min(1.0, band.landings_covered / result.flight_cycles),
        fatigue_index_with_imputed=None if with_imputed is None else with_imputed[0],
        remaining_flight_cycles_with_imputed=None if with_imputed is None else with_imputed[1],
    )


def landing_bands(session: Session, flight_id: int, versions: Versions) -> dict[tuple[int, str], LandingBand]:
    """The flight's landing bands under the versions and bands in force, by (landing id, position)."""
    config = band_config(versions)
    if config is None:
        return {}
    rows = session.scalars(
        select(LandingBand).where(
            LandingBand.flight_id == flight_id,
            LandingBand.model_version == versions.model_version,
            LandingBand.band_version == config.band_version,
        )
    ).all()
    return {(row.landing_id, row.position): row for row in rows}


def gear_landing_band(row: LandingBand | None, damage_increment: float | None) -> GearLandingBand | None:
    """The API view of a landing band; the counted increment scaled by the damage-ratio band."""
    if row is None:
        return None
    ratio = Band(**row.damage_ratio_band)
    nominal = row.nominal_damage

    def times(value: float | None, q: float | None) -> float | None:
        return None if value is None or q is None else value * q

    from models.observer import band_coverage

    from_ratio = [times(nominal, q) for q in (ratio.p5, ratio.p50, ratio.p95)]
    usable = row.samples - row.failed_samples
    return GearLandingBand(
        samples=usable,
        nominal_coverage=band_coverage(usable),
        band_version=row.band_version,
        model_version=row.model_version,
        failed_samples=row.failed_samples,
        peaks={c: Band(**b) for c, b in row.peak_bands.items()},
        damage=Band(p5=from_ratio[0], p50=from_ratio[1], p95=from_ratio[2]),
        damage_ratio=ratio,
        damage_increment=None
        if damage_increment is None
        else Band(
            **{k: times(damage_increment, q) for k, q in zip(("p5", "p50", "p95"), (ratio.p5, ratio.p50, ratio.p95))}
        ),
    )
