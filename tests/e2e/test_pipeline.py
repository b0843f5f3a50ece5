"""Upload -> broker -> real worker process -> observer -> damage per component -> fatigue over HTTP.

The truth is an offline computation by this test over the same files with the public library
(``models.observer.observe``, ``models.fatigue``), in touchdown order; the synthetic flights are
generated once per session (``models.synth``) and their offline observations are cached, since the
observer costs seconds of CPU per flight.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.fatigue.tables import DamageContribution
from app.flights.tables import Flight, FlightFile
from app.processing.queue import celery_app
from app.processing.tables import ProcessingJob
from app.processing.task_names import PROCESS_FLIGHT_TASK
from models.fatigue import FatigueModel, HotSpotSet, landing_load_history, remaining_flight_cycles, static_axle_load
from models.flight_data import FlightData, read_flight_file, write_hdf5
from models.observer import load_aircraft_definition, observe
from models.synth import generate_dataset
from tests.e2e.helpers import MAIN_GEAR, aircraft_with_main_gears, qar_file, upload, wait_for_flight

OBSERVE_TIMEOUT_S = 120.0  # a flight costs seconds of observer CPU on a shared machine


@dataclass
class SynthFlights:
    """Synthetic QAR files of one aircraft in touchdown order, with their offline observations (cached)."""

    paths: list[Path]
    _observed: dict[Path, object]

    def observed(self, path: Path):
        if path not in self._observed:
            self._observed[path] = observe(read_flight_file(path), load_aircraft_definition())
        return self._observed[path]


@pytest.fixture(scope="session")
def synth_flights(tmp_path_factory: pytest.TempPathFactory) -> SynthFlights:
    out = tmp_path_factory.mktemp("synth")
    manifest = generate_dataset(out, 3, seed=11, rate=50.0, noise="white", tails=("D-AGLA",))
    return SynthFlights([out / e["files"]["qar_hdf5"]["name"] for e in manifest["flights"]], {})


def offline_fatigue(flights: SynthFlights, paths: list[Path], position: str) -> tuple[float, float | None, int]:
    """FI, remaining flight cycles and landings of one gear over ``paths`` in order, by the library alone."""
    model = FatigueModel(HotSpotSet.load())
    state, closed, landings = model.new_state(), np.zeros(model.shape), 0
    for path in paths:
        for landing in flights.observed(path).landings:
            ground = static_axle_load(position, landing.gross_weight)
            step = model.flight(state, landing_load_history(landing.gears[position].axle_load, ground))
            state, closed, landings = step.state, closed + step.damage, landings + 1
    assessment = model.assess(closed, state, flight_cycles=landings, scatter_factor=3.0)
    # d = 1: with fewer landings than the damage-rate window the recent mean is the lifetime mean
    remaining = remaining_flight_cycles(assessment.gear_damage, landings, 3.0, 1.0)
    return assessment.remaining.fatigue_index, remaining.remaining_flight_cycles, landings


@pytest.fixture
def fleet(client, tenant) -> dict[str, int]:
    """Aircraft D-AGLA with a main-gear strut installed at each main gear before the first flight."""
    return aircraft_with_main_gears(client, tenant)


def fatigue_of(client, tenant, component_id: int) -> dict:
    return client.get(f"/v1/components/{component_id}/fatigue", headers=tenant.headers).raise_for_status().json()


def assert_matches_offline(client, tenant, fleet, synth_flights, paths) -> None:
    for position in MAIN_GEAR:
        served = fatigue_of(client, tenant, fleet[position])["fatigue"]
        fi, remaining, landings = offline_fatigue(synth_flights, paths, position)
        assert served["flight_cycles"] == landings
        assert served["fatigue_index"] == pytest.approx(fi, rel=1e-9)
        assert served["remaining_flight_cycles"] == pytest.approx(remaining, rel=1e-9)


def job_of(session: Session, flight_id: int) -> ProcessingJob:
    session.expire_all()
    return session.scalars(select(ProcessingJob).where(ProcessingJob.flight_id == flight_id)).one()


def test_uploaded_flights_give_the_offline_fatigue_in_any_order_exactly_once(
    client, tenant, fleet, synth_flights, start_worker, db_session
) -> None:
    paths = synth_flights.paths
    uploads = [upload(client, tenant, fleet["aircraft"], path) for path in reversed(paths)]  # latest first
    assert [u.status_code for u in uploads] == [202, 202, 202]
    ids = [u.json()["flight_id"] for u in uploads]
    celery_app.send_task(PROCESS_FLIGHT_TASK, args=[job_of(db_session, ids[0]).id])  # a duplicate delivery
    worker = start_worker()
    for flight_id in ids:
        flight = wait_for_flight(client, tenant, flight_id, timeout=OBSERVE_TIMEOUT_S)
        assert flight["status"] == "processed", (flight["error"], worker.output()[-3000:])
    assert_matches_offline(client, tenant, fleet, synth_flights, paths)

    # the same file again: the existing flight, nothing counted twice
    again = upload(client, tenant, fleet["aircraft"], paths[0])
    assert (again.status_code, again.json()["flight_id"]) == (200, ids[-1])
    worker.wait_for_log(": 'skipped'")
    assert [job_of(db_session, i).attempts for i in ids] == [1, 1, 1]
    assert db_session.scalar(select(func.count()).select_from(DamageContribution)) == len(paths) * len(MAIN_GEAR)
    assert_matches_offline(client, tenant, fleet, synth_flights, paths)

    # per flight: status, quality, peak loads, damage per component; history in touchdown order
    detail = client.get(f"/v1/flights/{ids[-1]}", headers=tenant.headers).json()
    landing = detail["processing"]["landings"][0]
    assert {g["position"]: g["component_id"] for g in landing["gears"]} == {p: fleet[p] for p in MAIN_GEAR}
    assert all(g["damage_increment"] > 0 and g["peaks"]["Fz"]["value"] > 0 for g in landing["gears"])
    assert {c["criterion"] for c in landing["hard_landing_checks"]} >= {"normal_load_factor", "sink_speed", "bounced"}
    assert detail["processing"]["file_sha256"] == detail["file"]["sha256"]
    data_quality = detail["processing"]["quality"]["data"]  # the file's data-quality report, stored
    assert data_quality["ok"] and data_quality["missing_required"] == [] and data_quality["rates_too_low"] == []
    history = client.get(f"/v1/components/{fleet['MLG-L']}/fatigue/history", headers=tenant.headers).json()
    assert [p["flight_id"] for p in history["items"]] == list(reversed(ids))
    assert [p["flight_cycles"] for p in history["items"]] == [1, 2, 3]
    gear = client.get(f"/v1/aircraft/{fleet['aircraft']}/gears/MLG-R/fatigue", headers=tenant.headers).json()
    assert gear["component_id"] == fleet["MLG-R"]
    assert gear["fatigue"] == fatigue_of(client, tenant, fleet["MLG-R"])["fatigue"]
    summary = client.get("/v1/fleet/gears", params={"position": "MLG-L"}, headers=tenant.headers).json()
    assert [(g["component_id"], g["fatigue"]["flight_cycles"]) for g in summary["items"]] == [(fleet["MLG-L"], 3)]
    raw = client.get(f"/v1/flights/{ids[0]}/file", headers=tenant.headers)
    assert raw.content == paths[-1].read_bytes()


def test_a_worker_killed_mid_flight_is_replaced_and_nothing_is_counted_twice(
    client, tenant, fleet, synth_flights, start_worker, reconfigure, db_session
) -> None:
    reconfigure(job_heartbeat_interval_s=0.5, job_heartbeat_timeout_s=3, redispatch_grace_s=2, sweep_interval_s=1)
    path = synth_flights.paths[0]
    victim = start_worker()
    flight_id = upload(client, tenant, fleet["aircraft"], path).json()["flight_id"]
    deadline = time.monotonic() + 60
    while job_of(db_session, flight_id).status != "running":  # the observer is running
        assert time.monotonic() < deadline, victim.output()
        time.sleep(0.05)
    victim.kill()
    start_worker()  # its sweep re-sends the job once the victim's heartbeat is stale
    assert wait_for_flight(client, tenant, flight_id, timeout=OBSERVE_TIMEOUT_S)["status"] == "processed"
    assert job_of(db_session, flight_id).attempts == 2
    assert db_session.scalar(select(func.count()).select_from(DamageContribution)) == len(MAIN_GEAR)
    assert_matches_offline(client, tenant, fleet, synth_flights, [path])
    ready = client.get("/health/ready").json()
    assert ready["worker"]["consuming"] is True


def recorded_as(path: Path, renames: dict[str, str], out: Path) -> Path:
    """The flight of ``path`` written again with some parameters under recorder names (``renames``)."""
    flight = read_flight_file(path)
    renamed = FlightData(attributes=dict(flight.attributes), stated_duration=flight.stated_duration)
    for name, p in flight.parameters.items():
        renamed.add(replace(p, name=renames.get(name, name)))
    write_hdf5(renamed, out)
    return out


def test_a_file_failed_for_an_unmapped_name_is_reprocessed_as_stored_after_a_mapping_fix(
    client, tenant, fleet, synth_flights, start_worker, settings, db_session, tmp_path
) -> None:
    """Its recorder calls the gross weight ``GWT_KG``: the file is stored and fails naming the missing channel;
    the operator's parameter mapping then says what ``GWT_KG`` is, and the stored file itself (not a repaired
    upload) is processed again, giving the fatigue of the flight it records."""
    path = synth_flights.paths[1]
    original = recorded_as(path, {"Gross Weight": "GWT_KG"}, tmp_path / "gwt_kg.h5")
    worker = start_worker()
    accepted = upload(client, tenant, fleet["aircraft"], original)
    assert accepted.status_code == 202, accepted.text
    flight_id = accepted.json()["flight_id"]
    flight = wait_for_flight(client, tenant, flight_id, timeout=OBSERVE_TIMEOUT_S)
    assert flight["status"] == "failed" and flight["error"] == "required channel(s) not recorded: 'Gross Weight'"
    assert "Retry in" not in worker.output()
    assert fatigue_of(client, tenant, fleet["MLG-L"])["fatigue"]["flight_cycles"] == 0

    mapping = {"name": "acme-qar", "version": "2", "parameters": {"GWT_KG": {"name": "Gross Weight", "units": "kg"}}}
    client.put("/v1/parameter-mapping", json=mapping, headers=tenant.headers).raise_for_status()
    reprocess = client.post(f"/v1/flights/{flight_id}/reprocess", headers=tenant.headers)
    assert reprocess.status_code == 202, reprocess.text
    flight = wait_for_flight(client, tenant, flight_id, timeout=OBSERVE_TIMEOUT_S)
    assert flight["status"] == "processed", (flight["error"], worker.output()[-3000:])
    assert "Gross Weight" in flight["parameters"] and "GWT_KG" not in flight["parameters"]
    stored = db_session.scalars(select(FlightFile).join(Flight).where(Flight.id == flight_id)).one()
    assert (settings.resolved_storage_dir / stored.storage_path).read_bytes() == original.read_bytes()
    assert flight["file"]["sha256"] == stored.sha256
    assert_matches_offline(client, tenant, fleet, synth_flights, [path])
    assert job_of(db_session, flight_id).attempts == 2


def test_a_file_the_observer_cannot_use_fails_with_its_reason(
    client, tenant, fleet, start_worker: Callable, tmp_path
) -> None:
    start_worker()
    flight_id = upload(client, tenant, fleet["aircraft"], qar_file(tmp_path)).json()["flight_id"]
    flight = wait_for_flight(client, tenant, flight_id)
    assert flight["status"] == "failed"
    assert flight["error"].startswith("required channel(s) not recorded") and "internal" not in flight["error"]
