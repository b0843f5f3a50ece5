"""The tail number a file records must be the aircraft it is uploaded for: refused (422) before anything is stored."""

from __future__ import annotations

from pathlib import Path

import h5py
import pytest
from sqlalchemy import func, select

from app.fleet.tables import Aircraft
from app.flights.tables import Flight, FlightFile
from models.flight_data import write_csv, write_hdf5, write_parquet
from tests.app.test_upload import qar_flight
from tests.fda_files import write_fda_touchdown


def aircraft(client, tenant, registration: str) -> int:  # type: ignore[no-untyped-def]
    body = {"registration": registration, "msn": registration[-3:], "aircraft_type": "A320"}
    return client.post("/v1/aircraft", json=body, headers=tenant.headers).raise_for_status().json()["id"]


def post(client, tenant, aircraft_id: int, path: Path):  # type: ignore[no-untyped-def]
    with path.open("rb") as fh:
        return client.post(
            f"/v1/aircraft/{aircraft_id}/flights", headers=tenant.headers, files={"file": (path.name, fh, "")}
        )


def stored_files(settings) -> list[Path]:  # type: ignore[no-untyped-def]
    return [p for p in settings.resolved_storage_dir.rglob("*") if p.is_file()]


@pytest.mark.parametrize("writer", [write_hdf5, write_csv, write_parquet], ids=["hdf5", "csv", "parquet"])
def test_a_file_of_another_aircraft_is_refused_naming_both(client, tenant, settings, db_session, tmp_path, writer):  # type: ignore[no-untyped-def]
    target = aircraft(client, tenant, "D-AGLB")
    path = tmp_path / "d-agla.qar"
    writer(qar_flight(), path)  # recorded on D-AGLA
    response = post(client, tenant, target, path)
    assert response.status_code == 422 and response.headers["content-type"] == "application/problem+json"
    problem = response.json()
    assert problem["type"].endswith("tail-number-mismatch") and "'D-AGLA'" in problem["detail"]
    assert "'D-AGLB'" in problem["detail"]
    assert (problem["recorded_tail_number"], problem["registration"]) == ("D-AGLA", "D-AGLB")
    assert stored_files(settings) == []
    assert db_session.scalar(select(func.count()).select_from(FlightFile)) == 0
    assert db_session.scalar(select(func.count()).select_from(Flight)) == 0


def test_flight_data_analyzer_aircraft_info_names_the_aircraft(client, tenant, tmp_path):  # type: ignore[no-untyped-def]
    path = write_fda_touchdown(tmp_path / "fda.h5")  # aircraft_info: {"Tail Number": "G-FDAX", ...}, pickled
    refused = post(client, tenant, aircraft(client, tenant, "G-FDAY"), path)
    assert refused.status_code == 422 and refused.json()["recorded_tail_number"] == "G-FDAX"
    assert post(client, tenant, aircraft(client, tenant, "G-FDAX"), path).status_code == 202


@pytest.mark.parametrize("recorded", ["D-AGLA", "dagla", "D AGLA"])
def test_spellings_of_the_same_registration_are_accepted(client, tenant, tmp_path, recorded):  # type: ignore[no-untyped-def]
    flight = qar_flight()
    flight.attributes["tailmark"] = recorded
    write_hdf5(flight, tmp_path / "f.h5")
    assert post(client, tenant, aircraft(client, tenant, "D-AGLA"), tmp_path / "f.h5").status_code == 202


def test_a_file_without_a_tail_number_is_accepted(client, tenant, tmp_path):  # type: ignore[no-untyped-def]
    flight = qar_flight()
    del flight.attributes["tailmark"]
    write_csv(flight, tmp_path / "anonymous.csv")
    assert post(client, tenant, aircraft(client, tenant, "D-AGLB"), tmp_path / "anonymous.csv").status_code == 202


def test_sending_a_failed_flight_again_is_checked_against_its_aircraft(client, tenant, db_session, tmp_path):  # type: ignore[no-untyped-def]
    """A re-upload of a failed flight's file re-runs the upload check, the tail number included."""
    target = aircraft(client, tenant, "D-AGLA")
    write_hdf5(qar_flight(), tmp_path / "f.h5")
    flight_id = post(client, tenant, target, tmp_path / "f.h5").json()["flight_id"]
    db_session.get_one(Flight, flight_id).status = "failed"
    db_session.get_one(Aircraft, target).registration = "D-AGLZ"  # re-registered since: the file names another
    db_session.commit()
    again = post(client, tenant, target, tmp_path / "f.h5")
    assert again.status_code == 422 and again.json()["registration"] == "D-AGLZ"


@pytest.mark.parametrize("writer", [write_hdf5, write_csv], ids=["hdf5", "csv"])
def test_large_attributes_before_the_tail_number_do_not_hide_it(client, tenant, tmp_path, writer):  # type: ignore[no-untyped-def]
    """The stored attributes are capped (256 KB of JSON, in file order): the tail number is read from the file's
    attributes themselves, so big attributes ahead of it (FDA files carry large pickled ones) cannot skip the check."""
    flight = qar_flight()  # recorded on D-AGLA
    flight.attributes = {**{f"cache_{i}": "x" * 60_000 for i in range(5)}, "tailmark": "D-AGLA"}
    writer(flight, tmp_path / "big-attributes.qar")
    response = post(client, tenant, aircraft(client, tenant, "D-AGLB"), tmp_path / "big-attributes.qar")
    assert response.status_code == 422 and response.json()["recorded_tail_number"] == "D-AGLA"


def test_a_file_naming_two_aircraft_is_refused_for_either(client, tenant, tmp_path):  # type: ignore[no-untyped-def]
    """``tailmark`` and FlightDataAnalyzer's ``aircraft_info`` disagreeing: refused whichever of them the aircraft
    matches (the file's own records contradict each other, so nothing confirms the aircraft)."""
    path = write_fda_touchdown(tmp_path / "fda.h5", tail_number="G-FDAX")
    with h5py.File(path, "a") as hdf:
        hdf.attrs["tailmark"] = "G-FDAY"
    for registration, other in (("G-FDAY", "G-FDAX"), ("G-FDAX", "G-FDAY")):
        refused = post(client, tenant, aircraft(client, tenant, registration), path)
        assert refused.status_code == 422 and refused.json()["recorded_tail_number"] == other, refused.text
