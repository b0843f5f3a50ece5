"""The observer stage of a flight: decode the file once, observe each landing, store the loads.

:func:`observe_flight` is the pure part run outside any transaction (the loads files it writes
are content-addressed, so a repeated run writes the same files); :func:`record_observation`
stores its rows. An observation already stored for the flight, observer version and
aircraft-definition hash is reused: the observer then does not run again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.processing.engine import Versions, aircraft_definition, save_loads
from app.processing.hard_landing import HardLandingCriteria, check_landing
from app.processing.tables import FlightObservation, ObservedGearLoads, ObservedLanding
from models.flight_data import FlightData, FlightDataError, ParameterMapping, ReadLimits, read_flight_file
from models.flight_data.quality import quality_report
from models.flight_data.summary import FlightSummary, summarise_flight


class ProcessingInputError(ValueError):
    """A flight that cannot be processed as it is (the message says why, for the client)."""


@dataclass(frozen=True)
class GearLoadsRecord:
    """One gear's stored axle loads (``storage_path``) and their sample times, s from file start (``time_path``)."""

    position: str
    storage_path: str
    sha256: str
    n_samples: int
    peaks: dict[str, dict[str, float]]
    time_path: str


@dataclass(frozen=True)
class LandingRecord:
    landing_index: int
    touchdown_time_s: float
    bounced: bool
    sink_speed: float
    normal_load_factor: float
    gross_weight: float
    gears: list[GearLoadsRecord]


@dataclass(frozen=True)
class ObservationRecord:
    channels_used: list[str]
    quality: dict[str, Any]
    landings: list[LandingRecord]


def plain_json(value: Any) -> Any:
    """``value`` with numpy scalars and arrays as plain Python, non-finite floats as text (JSON-safe)."""
    if isinstance(value, dict):
        return {str(k): plain_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain_json(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def _finite(value: float, what: str) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ProcessingInputError(f"the observer gave no finite {what}")
    return value


def observe_flight(flight: FlightData, operator_id: int, storage_dir: Path, versions: Versions) -> ObservationRecord:
    """Run the loads observer on a decoded flight and store each gear's axle loads."""
    from models.observer import ObserverError, observe

    try:
        observed = observe(flight, aircraft_definition())
    except ObserverError as exc:
        raise ProcessingInputError(str(exc)) from None
    if observed.observer_version != versions.observer_version or observed.aircraft_sha256 != versions.aircraft_sha256:
        raise RuntimeError("observer result carries other versions than the ones in force")
    landings = []
    for index, landing in enumerate(observed.landings):
        gears = []
        for position, loads in sorted(landing.gears.items()):
            path, sha256 = save_loads(storage_dir, operator_id, loads.axle_load)
            peaks = {name: {"value": float(v), "time_s": float(t)} for name, (v, t) in loads.peaks.items()}
            time_path, _ = save_loads(storage_dir, operator_id, loads.time)  # both gears share one time file
            gears.append(GearLoadsRecord(position, path, sha256, int(loads.axle_load.shape[0]), peaks, time_path))
        landings.append(
            LandingRecord(
                landing_index=index,
                touchdown_time_s=_finite(landing.touchdown_time, "touchdown time"),
                bounced=bool(landing.bounced),
                sink_speed=_finite(landing.sink_speed, "sink speed"),
                normal_load_factor=_finite(landing.normal_load_factor, "normal load factor"),
                gross_weight=_finite(landing.gross_weight, "gross weight"),
                gears=gears,
            )
        )
    quality = {**plain_json(observed.quality), "data": data_quality(flight, aircraft_definition())}
    return ObservationRecord(list(observed.channels_used), quality, landings)


def data_quality(flight: FlightData, aircraft: Any) -> dict[str, Any]:
    """The file's data-quality report against the observer's channel rates (models.flight_data.quality)."""
    from models.observer.channels import channel_rates

    required, optional = channel_rates(aircraft)
    return quality_report(flight, required_rates=required, optional_rates=optional)


def observer_channels() -> list[str]:
    """Names of the channels the observer reads (the only ones the worker decodes)."""
    from models.observer.channels import channel_rates

    required, optional = channel_rates(aircraft_definition())
    return [*required, *optional]


@dataclass(frozen=True)
class FlightInputs:
    """What the process job loads: the stored file, the operator's parameter mapping, whose flight,
    whether an observation is cached and whether the file passed the current upload structure check."""

    path: Path
    operator_id: int
    storage_dir: Path
    limits: ReadLimits
    mapping: ParameterMapping
    versions: Versions
    cached: bool
    structure_checked: bool


@dataclass(frozen=True)
class FlightOutcome:
    """Decoded summary of the file and, unless cached, the new observation."""

    summary: FlightSummary
    observation: ObservationRecord | None


def process_file(inputs: FlightInputs) -> FlightOutcome:
    """Decode the file once (not walked again when it passed the upload's structure check), summarise it
    and (unless cached) observe its landings, which need the recording start to be placed in time."""
    flight = read_flight_file(
        inputs.path,
        limits=inputs.limits,
        mapping=inputs.mapping,
        parameters=observer_channels(),
        structure_checked=inputs.structure_checked,
    )
    summary = summarise_flight(flight.header())
    if inputs.cached:
        return FlightOutcome(summary, None)
    observation = observe_flight(flight, inputs.operator_id, inputs.storage_dir, inputs.versions)
    if observation.landings and summary.recorded_start is None:
        raise ProcessingInputError(
            "the file has no recording start (attribute 'start_datetime' or 'start_timestamp'): its landings "
            "cannot be placed on the log card"
        )
    return FlightOutcome(summary, observation)


def find_observation(session: Session, flight_id: int, versions: Versions) -> FlightObservation | None:
    """The stored observation of a flight under ``versions``, if any."""
    return session.scalars(
        select(FlightObservation).where(
            FlightObservation.flight_id == flight_id,
            FlightObservation.observer_version == versions.observer_version,
            FlightObservation.aircraft_sha256 == versions.aircraft_sha256,
        )
    ).one_or_none()


def record_observation(
    session: Session,
    flight_id: int,
    aircraft_id: int,
    recorded_start: datetime | None,
    observation: ObservationRecord,
    versions: Versions,
    criteria: HardLandingCriteria,
) -> FlightObservation:
    """Store an observation, its landings (with the hard-landing checks) and gear loads; ``recorded_start``
    is None only for an observation without landings (:func:`process_file` refuses the others)."""
    row = FlightObservation(
        flight_id=flight_id,
        observer_version=versions.observer_version,
        aircraft_sha256=versions.aircraft_sha256,
        channels_used=observation.channels_used,
        quality=observation.quality,
    )
    session.add(row)
    session.flush()
    for landing in observation.landings:
        assert recorded_start is not None, "process_file refuses landings without a recording start"
        peak_fz = {g.position: g.peaks.get("Fz", {}).get("value", 0.0) for g in landing.gears}
        checks = check_landing(
            criteria,
            normal_load_factor=landing.normal_load_factor,
            sink_speed=landing.sink_speed,
            gross_weight=landing.gross_weight,
            bounced=landing.bounced,
            peak_vertical_load=peak_fz,
        )
        landing_row = ObservedLanding(
            observation_id=row.id,
            flight_id=flight_id,
            aircraft_id=aircraft_id,
            landing_index=landing.landing_index,
            touchdown_time_s=landing.touchdown_time_s,
            touchdown_at=recorded_start + timedelta(seconds=landing.touchdown_time_s),
            bounced=landing.bounced,
            sink_speed=landing.sink_speed,
            normal_load_factor=landing.normal_load_factor,
            gross_weight=landing.gross_weight,
            hard_landing=any(c["exceeded"] for c in checks),
            hard_landing_checks=checks,
        )
        session.add(landing_row)
        session.flush()
        for gear in landing.gears:
            session.add(
                ObservedGearLoads(
                    landing_id=landing_row.id,
                    position=gear.position,
                    storage_path=gear.storage_path,
                    sha256=gear.sha256,
                    n_samples=gear.n_samples,
                    peaks=gear.peaks,
                    time_path=gear.time_path,
                )
            )
    session.flush()
    return row


#: errors of a flight's input that fail it with their own message (never retried)
INPUT_ERRORS = (FlightDataError, ProcessingInputError)
