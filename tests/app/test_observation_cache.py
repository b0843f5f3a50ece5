"""Stored observations: reused only under the observer rules that made them; loads served on their time axis."""

from __future__ import annotations

from datetime import timedelta

import numpy as np
from sqlalchemy import select

from app.db import get_sessionmaker
from app.flights.tables import Flight
from app.processing.engine import current_versions, save_loads
from app.processing.hard_landing import HardLandingCriteria
from app.processing.jobs import run_job
from app.processing.observation import (
    INPUT_ERRORS,
    GearLoadsRecord,
    LandingRecord,
    ObservationRecord,
    record_observation,
)
from app.processing.service import PROCESS_FLIGHT_STEPS
from app.processing.tables import PROCESS_FLIGHT, FlightObservation, ObservedGearLoads, ObservedLanding, ProcessingJob
from models.flight_data import FlightData, Parameter, write_hdf5
from models.flight_data import parameters as names
from models.observer import load_aircraft_definition
from tests.app.test_processing_fatigue import T0, Fleet, touchdown_loads
from tests.e2e.helpers import upload

#: the observer version before the touchdown gross-weight and CG plausibility check (review F3)
VERSION_WITHOUT_MASS_CHECK = "observer-1.0"


def gross_weight_in_grams(path) -> None:
    """20 s with every channel the observer requires and a weight-on-wheels step at 10 s, the gross weight
    recorded in grams on a kg column (x1000): observer-1.0 observed it, later versions refuse it."""
    flight = FlightData(attributes={"tailmark": "D-AGLA", "start_datetime": "2026-03-01T10:15:00+00:00"})
    seconds = 20

    def add(name: str, value: float | np.ndarray, rate: float, units: str, **states) -> None:
        data = np.full(int(seconds * rate), value, dtype=float) if np.ndim(value) == 0 else value
        flight.add(Parameter(name, data, rate, units=units, **states))

    add(names.ACCELERATION_NORMAL, 1.0, 16.0, "g")
    add(names.ACCELERATION_LONGITUDINAL, 0.0, 16.0, "g")
    add(names.ACCELERATION_LATERAL, 0.0, 16.0, "g")
    add(names.PITCH, 3.0, 4.0, "deg")
    add(names.ROLL, 0.0, 4.0, "deg")
    add(names.HEADING, 90.0, 1.0, "deg")
    add(names.GROUNDSPEED, 130.0, 1.0, "kt")
    add(names.VERTICAL_SPEED, -600.0, 1.0, "ft/min")
    add(names.GROSS_WEIGHT, 60e6, 1.0, "kg")
    on_ground = (np.arange(seconds * 4) >= 40).astype(float)
    for name in load_aircraft_definition().weight_on_wheels.values():
        add(name, on_ground, 4.0, "", values_mapping={0: "Air", 1: "Ground"})
    write_hdf5(flight, path)


def test_an_observation_made_under_older_observer_rules_is_recomputed(client, tenant, db_session, tmp_path) -> None:
    """Review F3: a flight observed before the gross-weight check stayed ``processed`` with loads from a weight
    in the wrong unit, since its cached observation kept being reused. Stored under observer-1.0, it is not
    reused: the admin recompute processes the flight again, and it fails naming the weight."""
    body = {"registration": "D-AGLA", "msn": "5012", "aircraft_type": "A320-214"}
    aircraft_id = client.post("/v1/aircraft", json=body, headers=tenant.headers).raise_for_status().json()["id"]
    gross_weight_in_grams(tmp_path / "grams.h5")
    flight_id = upload(client, tenant, aircraft_id, tmp_path / "grams.h5").raise_for_status().json()["flight_id"]
    # what observer-1.0 left: the flight processed, an observation with a landing, its job closed
    old = FlightObservation(
        flight_id=flight_id,
        observer_version=VERSION_WITHOUT_MASS_CHECK,
        aircraft_sha256=current_versions().aircraft_sha256,
        channels_used=[],
        quality={},
    )
    db_session.add(old)
    db_session.flush()
    db_session.add(
        ObservedLanding(
            observation_id=old.id,
            flight_id=flight_id,
            aircraft_id=aircraft_id,
            landing_index=0,
            touchdown_time_s=10.0,
            touchdown_at=T0,
            bounced=False,
            sink_speed=3.0,
            normal_load_factor=1.0,
            gross_weight=60e6,
            hard_landing=False,
            hard_landing_checks=[],
        )
    )
    db_session.get_one(Flight, flight_id).status = "processed"
    job = db_session.scalars(select(ProcessingJob).where(ProcessingJob.flight_id == flight_id)).one()
    job.status, job.attempts = "succeeded", 1
    db_session.commit()

    accepted = client.post("/v1/admin/recompute", headers=tenant.headers)
    assert accepted.status_code == 202 and accepted.json()["flights_requeued"] == 1, accepted.text
    db_session.expire_all()
    job = db_session.scalars(select(ProcessingJob).where(ProcessingJob.kind == PROCESS_FLIGHT)).one()
    assert job.status == "queued"
    assert run_job(get_sessionmaker(), PROCESS_FLIGHT_STEPS, job.id, "t-1", INPUT_ERRORS) == "failed"
    flight = client.get(f"/v1/flights/{flight_id}", headers=tenant.headers).json()
    assert flight["status"] == "failed" and flight["processing"] is None
    assert "'Gross Weight' at touchdown is 6e+07 kg, outside the plausible" in flight["error"]


def test_landing_loads_are_served_at_their_stored_sample_times(client, tenant, settings, db_session) -> None:
    """The time of every sample is the one stored with the loads, also where the step changes (the observer's
    output steps 0.5 ms at a change of simulation phase) and whatever the peaks say (none stored here)."""
    fleet = Fleet(db_session, tenant.operator_id, settings.resolved_storage_dir)
    flight = fleet.flight(0)
    history = touchdown_loads(3)
    times = 41.25 + np.r_[np.arange(100) * 0.0005, 0.05 + np.arange(len(history) - 100) * 0.001]
    path, digest = save_loads(settings.resolved_storage_dir, tenant.operator_id, history)
    times_path, _ = save_loads(settings.resolved_storage_dir, tenant.operator_id, times)
    gear = GearLoadsRecord("MLG-L", path, digest, len(history), {}, times_path)
    landing = LandingRecord(0, 41.4, False, 1.2, 1.3, 60_000.0, [gear])
    observation = ObservationRecord([], {}, [landing])
    record_observation(
        db_session, flight.id, fleet.aircraft.id, T0 - timedelta(seconds=41.4), observation, current_versions(),
        HardLandingCriteria(),
    )  # fmt: skip
    db_session.commit()
    assert db_session.scalars(select(ObservedGearLoads)).one().time_path == times_path

    served = client.get(f"/v1/flights/{flight.id}/landings/0/loads", headers=tenant.headers).raise_for_status().json()
    (series,) = served["gears"]
    np.testing.assert_array_equal(series["time_s"], times)
    np.testing.assert_array_equal(series["Fz"], history[:, 2])
