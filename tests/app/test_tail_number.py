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


def aircraft(client, tenant, registration: str) -> int:
    body = {"registration": registration, "msn": registration[-3:], "aircraft_type": "A320"}
    return client.post("/v1/aircraft", json=body, headers=tenant.headers).raise_for_status().json()["id"]


def post(client, tenant, aircraft_id: int, path: Path):
    with path.open("rb") as fh:
        return client.post(
            f"/v1/aircraft/{aircraft_id}/flights", headers=tenant.headers, files={"file": (path.name, fh, "")}
        )


def stored_files(settings) -> list[Path]:
    return [p for p in settings.resolved_storage_dir.rglob("*") if p.is_file()]


@pytest.mark.parametrize("writer", [write_hdf5, write_csv, write_parquet], ids=["hdf5", "csv", "parquet"])
def test_a_file_of_another_aircraft_is_refused_naming_both(client, tenant, settings, db_session, tmp_path, writer):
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


def test_flight_data_analyzer_aircraft_info_names_the_aircraft(client, tenant, tmp_path):
    path = write_fda_touchdown(tmp_path / "fda.h5")  # aircraft_info: {"Tail Number": "G-FDAX", ...}, pickled
    refused = post(client, tenant, aircraft(client, tenant, "G-FDAY"), path)
    assert refused.status_code == 422 and refused.json()["recorded_tail_number"] == "G-FDAX"
    assert post(client, tenant, aircraft(client, tenant, "G-FDAX"), path).status_code == 202


@pytest.mark.parametrize("recorded", ["D-AGLA", "dagla", "D AGLA"])
def test_spellings_of_the_same_registration_are_accepted(client, tenant, tmp_path, recorded):
    flight = qar_flight()
    flight.attributes["tailmark"] = recorded
    write_hdf5(flight, tmp_path / "f.h5")
    assert post(client, tenant, aircraft(client, tenant, "D-AGLA"), tmp_path / "f.h5").status_code == 202


def test_a_file_without_a_tail_number_is_accepted(client, tenant, tmp_path):
    flight = qar_flight()
    del flight.attributes["tailmark"]
    write_csv(flight, tmp_path / "anonymous.csv")
    assert post(client, tenant, aircraft(client, tenant, "D-AGLB"), tmp_path / "anonymous.csv").status_code == 202


def test_sending_a_failed_flight_again_is_checked_against_its_aircraft(client, tenant, db_session, tmp_path):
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
def test_large_attributes_before_the_tail_number_do_not_hide_it(client, tenant, tmp_path, writer):
    """The stored attributes are capped (256 KB of JSON, in file order): the tail number is read from the file's
    attributes themselves, so big attributes ahead of it (FDA files carry large pickled ones) cannot skip the check."""
    flight = qar_flight()  # recorded on D-AGLA
    flight.attributes = {**{f"cache_{i}": "x" * 60_000 for i in range(5)}, "tailmark": "D-AGLA"}
    writer(flight, tmp_path / "big-attributes.qar")
    response = post(client, tenant, aircraft(client, tenant, "D-AGLB"), tmp_path / "big-attributes.qar")
    assert response.status_code == 422 and response.json()["recorded_tail_number"] == "D-AGLA"


def test_a_file_naming_two_aircraft_is_refused_for_either(client, tenant, tmp_path):
    """``tailmark`` and FlightDataAnalyzer's ``aircraft_info`` disagreeing: refused whichever of them the aircraft
    matches (the file's own records contradict each other, so nothing confirms the aircraft)."""
    path = write_fda_touchdown(tmp_path / "fda.h5", tail_number="G-FDAX")
    with h5py.File(path, "a") as hdf:
        hdf.attrs["tailmark"] = "G-FDAY"
    for registration, other in (("G-FDAY", "G-FDAX"), ("G-FDAX", "G-FDAY")):
        refused = post(client, tenant, aircraft(client, tenant, registration), path)
        assert refused.status_code == 422 and refused.json()["recorded_tail_number"] == other, refused.text


def change_registration(client, tenant, aircraft_id: int, registration: str, effective_at: str):
    body = {"registration": registration, "effective_at": effective_at}
    return client.post(f"/v1/aircraft/{aircraft_id}/registration-changes", json=body, headers=tenant.headers)


def recorded_on(tmp_path: Path, tail: str, start: str | None) -> Path:
    flight = qar_flight()
    flight.attributes["tailmark"] = tail
    if start is not None:
        flight.attributes["start_datetime"] = start
    path = tmp_path / f"{tail}-{start}.h5"
    write_hdf5(flight, path)
    return path


def test_a_re_registered_aircraft_takes_files_recorded_under_the_registration_in_force_then(client, tenant, tmp_path):
    """Re-registered D-AGLA -> D-AGLZ on 2025-06-01: a file is checked against the registration in force when it was
    recorded (a day's tolerance either side of the change), one without a recorded start against either."""
    target = aircraft(client, tenant, "D-AGLA")
    changed = change_registration(client, tenant, target, "d-aglz", "2025-06-01T00:00:00Z")
    assert changed.status_code == 201, changed.text
    assert (changed.json()["previous_registration"], changed.json()["registration"]) == ("D-AGLA", "D-AGLZ")
    assert client.get(f"/v1/aircraft/{target}", headers=tenant.headers).json()["registration"] == "D-AGLZ"
    cases = [
        ("D-AGLA", "2025-05-01T10:00:00Z", 202),  # before the change, old marks
        ("D-AGLZ", "2025-05-01T10:00:00Z", 422),  # new marks before the change: another aircraft's file
        ("D-AGLZ", "2025-07-01T10:00:00Z", 202),
        ("D-AGLA", "2025-07-01T10:00:00Z", 422),  # old marks long after: another aircraft's (re-issued) marks
        ("D-AGLA", "2025-06-01T20:00:00Z", 202),  # within a day of the change: recorder not yet reprogrammed
        ("D-AGLA", None, 202),
        ("D-AGLZ", None, 202),
        ("D-AGLB", None, 422),
    ]
    for tail, start, expected in cases:
        response = post(client, tenant, target, recorded_on(tmp_path, tail, start))
        assert response.status_code == expected, (tail, start, response.text)
    refused = post(client, tenant, target, recorded_on(tmp_path, "D-AGLZ", "2025-04-01T10:00:00Z")).json()
    assert (refused["recorded_tail_number"], refused["registration"]) == ("D-AGLZ", "D-AGLA")
    assert "2025-04-01" in refused["detail"]
    history = client.get(f"/v1/aircraft/{target}/registration-changes", headers=tenant.headers).json()
    assert [(c["previous_registration"], c["registration"]) for c in history["items"]] == [("D-AGLA", "D-AGLZ")]


def test_registration_changes_are_checked(client, tenant, other_tenant):
    target = aircraft(client, tenant, "D-AGLA")
    aircraft(client, tenant, "D-AGLB")
    assert change_registration(client, tenant, target, "D-AGLC", "2025-06-01T00:00:00Z").status_code == 201
    problems = [
        (change_registration(client, tenant, target, "D-AGLC", "2025-08-01T00:00:00Z"), 422, "registration-unchanged"),
        (change_registration(client, tenant, target, "D-AGLD", "2025-05-01T00:00:00Z"), 422, "out-of-order"),
        (change_registration(client, tenant, target, "D-AGLD", "2999-01-01T00:00:00Z"), 422, ""),  # future
        (change_registration(client, tenant, target, "D-AGLB", "2025-08-01T00:00:00Z"), 409, "conflict"),
        (change_registration(client, other_tenant, target, "D-AGLE", "2025-08-01T00:00:00Z"), 404, ""),
    ]
    for response, status, kind in problems:
        assert response.status_code == status, response.text
        assert response.headers["content-type"] == "application/problem+json" and kind in response.json()["type"]
    assert client.get(f"/v1/aircraft/{target}/registration-changes", headers=other_tenant.headers).status_code == 404
    assert client.get(f"/v1/aircraft/{target}", headers=tenant.headers).json()["registration"] == "D-AGLC"
    history = client.get(f"/v1/aircraft/{target}/registration-changes", headers=tenant.headers).json()
    assert history["total"] == 1
