"""QAR upload: streaming to storage, idempotency by content, limits, formats, broker outage, isolation."""

from __future__ import annotations

import asyncio
import hashlib
import json
import threading
import tracemalloc
from datetime import timedelta
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import func, select

from models.flight_data import FlightData, Parameter, write_csv, write_hdf5
from models.flight_data.hdf5 import STRUCTURE_CHECK_VERSION
from tests.hostile_files import build, refused_corpus, write_victim


def qar_flight(seed: int = 0) -> FlightData:
    """A small flight: 8 Hz normal acceleration and 4 Hz pitch over 4 s."""
    rng = np.random.default_rng(seed)
    flight = FlightData(attributes={"tailmark": "D-AGLA"})
    flight.add(Parameter("Acceleration Normal", 1.0 + 0.01 * rng.standard_normal(32), 8.0, units="g"))
    flight.add(Parameter("Pitch", rng.uniform(0, 5, 16), 4.0, units="deg"))
    return flight


@pytest.fixture
def csv_bytes(tmp_path: Path) -> bytes:
    path = tmp_path / "flight.csv"
    write_csv(qar_flight(), path)
    return path.read_bytes()


@pytest.fixture
def hdf5_bytes(tmp_path: Path) -> bytes:
    path = tmp_path / "flight.h5"
    write_hdf5(qar_flight(1), path)
    return path.read_bytes()


@pytest.fixture
def publish_to_test_broker(settings):
    """Make the API process publish to this test's broker (Celery's URL is fixed at import)."""
    from app.processing.queue import use_broker

    use_broker(settings.broker_url)
    yield
    use_broker(settings.broker_url)


@pytest.fixture
def aircraft_id(client, tenant) -> int:
    response = client.post(
        "/v1/aircraft", json={"registration": "D-AGLA", "msn": "1", "aircraft_type": "A320"}, headers=tenant.headers
    )
    return response.json()["id"]


def upload(client, tenant, aircraft_id, content: bytes, filename="flight.csv", content_type="text/csv"):
    return client.post(
        f"/v1/aircraft/{aircraft_id}/flights", files={"file": (filename, content, content_type)}, headers=tenant.headers
    )


def count(db_session, table) -> int:
    db_session.expire_all()
    return db_session.scalar(select(func.count()).select_from(table))


def queued_messages(settings) -> list[dict]:
    from app.broker import broker_client

    return [json.loads(m) for m in broker_client(settings.broker_url).lrange("gearlife", 0, -1)]


def staging_leftovers(settings) -> list[Path]:
    tmp = settings.resolved_storage_dir / "tmp"
    return list(tmp.iterdir()) if tmp.exists() else []


@pytest.mark.usefixtures("publish_to_test_broker")
def test_upload_stores_the_file_queues_processing_and_reports_status(
    client, tenant, aircraft_id, csv_bytes, settings, db_session
):
    from app.flights.tables import FlightFile
    from app.processing.tables import ProcessingJob

    response = upload(client, tenant, aircraft_id, csv_bytes)
    assert response.status_code == 202, response.text
    accepted = response.json()
    assert accepted["status"] == "received" and accepted["duplicate"] is False
    assert response.headers["Location"] == accepted["status_url"] == f"/v1/flights/{accepted['flight_id']}"

    status = client.get(accepted["status_url"], headers=tenant.headers).json()
    assert status["aircraft_id"] == aircraft_id and status["parameters"] is None
    assert status["file"]["sha256"] == hashlib.sha256(csv_bytes).hexdigest()
    assert status["file"]["size_bytes"] == len(csv_bytes)
    assert status["file"]["detected_format"] == "csv" and status["file"]["original_filename"] == "flight.csv"
    assert [(j["kind"], j["status"]) for j in status["jobs"]] == [("process_flight", "queued")]

    stored = db_session.scalars(select(FlightFile)).one()
    assert (settings.resolved_storage_dir / stored.storage_path).read_bytes() == csv_bytes
    job_id = db_session.scalars(select(ProcessingJob.id)).one()
    [message] = queued_messages(settings)
    assert message["headers"]["task"] == "gearlife.process_flight"
    assert json.loads(__import__("base64").b64decode(message["body"]))[0] == [job_id]
    assert staging_leftovers(settings) == []
    assert status["jobs"][0]["id"] == job_id  # the flight names its job, which the job endpoint reads
    job = client.get(f"/v1/processing-jobs/{job_id}", headers=tenant.headers).json()
    assert (job["flight_id"], job["kind"], job["status"]) == (accepted["flight_id"], "process_flight", "queued")


@pytest.mark.usefixtures("publish_to_test_broker")
def test_hdf5_upload_is_detected_and_stored_by_content_not_by_name(
    client, tenant, aircraft_id, hdf5_bytes, settings, db_session
):
    from app.flights.tables import FlightFile

    response = upload(client, tenant, aircraft_id, hdf5_bytes, "../../etc/passwd", "application/x-hdf5")
    assert response.status_code == 202
    status = client.get(response.json()["status_url"], headers=tenant.headers).json()
    assert status["file"]["detected_format"] == "hdf5"
    assert status["file"]["original_filename"] == "../../etc/passwd"  # kept as metadata only
    digest = hashlib.sha256(hdf5_bytes).hexdigest()
    stored = db_session.scalars(select(FlightFile)).one()
    assert stored.storage_path == f"{tenant.operator_id}/{digest[:2]}/{digest}.h5"
    assert (settings.resolved_storage_dir / stored.storage_path).read_bytes() == hdf5_bytes
    assert stored.structure_check_version == STRUCTURE_CHECK_VERSION  # the worker does not walk it again


@pytest.mark.usefixtures("publish_to_test_broker")
def test_same_file_again_returns_the_existing_flight(client, tenant, aircraft_id, csv_bytes, db_session, settings):
    from app.flights.tables import Flight
    from app.processing.tables import ProcessingJob

    first = upload(client, tenant, aircraft_id, csv_bytes).json()
    again = upload(client, tenant, aircraft_id, csv_bytes, filename="renamed.csv")
    assert again.status_code == 200
    assert again.json()["flight_id"] == first["flight_id"] and again.json()["duplicate"] is True
    assert count(db_session, Flight) == 1 and count(db_session, ProcessingJob) == 1
    assert len(queued_messages(settings)) == 1
    other = client.post(
        "/v1/aircraft", json={"registration": "D-AGLB", "msn": "2", "aircraft_type": "A320"}, headers=tenant.headers
    ).json()["id"]
    conflict = upload(client, tenant, other, csv_bytes)
    assert conflict.status_code == 409 and conflict.json()["flight_id"] == first["flight_id"]
    assert staging_leftovers(settings) == []


def test_concurrent_uploads_of_one_file_make_one_flight(settings, tenant, aircraft_id, csv_bytes, db_session):
    """Identical uploads race past the duplicate check; the unique (operator, sha256) admits one."""
    from app.db import get_sessionmaker
    from app.fleet.service import RegistrationHistory
    from app.flights.service import read_limits, register_upload
    from app.flights.staging import StagedFile
    from app.flights.tables import Flight, FlightFile

    n = 4
    barrier = threading.Barrier(n)
    results: list[tuple[int, bool]] = []
    digest = hashlib.sha256(csv_bytes).hexdigest()

    def send(i: int) -> None:
        path = settings.resolved_storage_dir / "tmp" / f"racer-{i}.part"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(csv_bytes)
        staged = StagedFile(path, digest, len(csv_bytes), csv_bytes[:64], "f.csv", "text/csv")
        with get_sessionmaker()() as session:
            barrier.wait()
            flight, job = register_upload(
                session,
                tenant.operator_id,
                aircraft_id,
                RegistrationHistory("D-AGLA"),
                None,
                staged,
                settings.resolved_storage_dir,
                read_limits(settings),
            )
            results.append((flight.id, job is not None))

    threads = [threading.Thread(target=send, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == n
    assert len({flight_id for flight_id, _ in results}) == 1
    assert sorted(created for _, created in results) == [False] * (n - 1) + [True]
    assert count(db_session, Flight) == 1 and count(db_session, FlightFile) == 1
    assert staging_leftovers(settings) == []


def test_concurrent_http_uploads_of_one_file_make_one_flight(
    client, tenant, aircraft_id, csv_bytes, db_session, publish_to_test_broker
):
    from app.flights.tables import Flight

    statuses: list[int] = []
    flight_ids: set[int] = set()

    def send() -> None:
        response = upload(client, tenant, aircraft_id, csv_bytes)
        statuses.append(response.status_code)
        flight_ids.add(response.json()["flight_id"])

    threads = [threading.Thread(target=send) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(statuses) == [200, 200, 200, 202] and len(flight_ids) == 1
    assert count(db_session, Flight) == 1


@pytest.mark.usefixtures("publish_to_test_broker")
@pytest.mark.parametrize("declare_length", [True, False])
def test_oversized_upload_is_413_and_leaves_nothing(
    client, tenant, aircraft_id, csv_bytes, reconfigure, db_session, declare_length
):
    from app.flights.tables import Flight

    settings = reconfigure(max_upload_bytes=len(csv_bytes) - 1)
    if declare_length:
        response = upload(client, tenant, aircraft_id, csv_bytes)
    else:  # chunked transfer: the limit is enforced while receiving
        boundary = "gearlifeboundary"
        body = (
            f'--{boundary}\r\nContent-Disposition: form-data; name="file"; filename="f.csv"\r\n\r\n'.encode()
            + csv_bytes
            + f"\r\n--{boundary}--\r\n".encode()
        )
        response = client.post(
            f"/v1/aircraft/{aircraft_id}/flights",
            content=iter([body[:100], body[100:]]),
            headers={**tenant.headers, "Content-Type": f"multipart/form-data; boundary={boundary}"},
        )
    assert response.status_code == 413, response.text
    assert response.headers["content-type"] == "application/problem+json"
    assert response.json()["max_upload_bytes"] == len(csv_bytes) - 1
    assert count(db_session, Flight) == 0
    assert staging_leftovers(settings) == []
    at_limit = csv_bytes.removesuffix(b"\r\n") + b"\n"  # one byte shorter: exactly the limit
    assert len(at_limit) == settings.max_upload_bytes
    assert upload(client, tenant, aircraft_id, at_limit).status_code == 202


@pytest.mark.usefixtures("publish_to_test_broker")
@pytest.mark.parametrize(
    "content, expected",
    [
        (b"PK\x03\x04 a zip archive, not flight data", 415),
        (b"", 415),
        (b"# gearlife-qar-csv 1\nTime [s],Pitch [deg]\n0.0,1.0\n", 422),  # one sample
        (b"# gearlife-qar-csv 1\nTime [s],Pitch [deg]\n0.0,1.0\n0.5,abc\n", 422),
        (b"# gearlife-qar-csv 1\nTime [s]\n0.0\n1.0\n", 422),  # no parameters
        (b"# gearlife-qar-csv 1\nTime [s],Pitch [deg]\n0.0,\xff\xfe\n1.0,2\n", 422),  # not UTF-8
        (b"\x89HDF\r\n\x1a\n" + b"\x00" * 200, 422),  # HDF5 signature, truncated body
        (b"# gearlife-qar-csv 1\n# start_datetime: 2999-01-01T00:00:00+00:00\nTime [s],Pitch [deg]\n0,1\n1,2\n", 422),
    ],
)
def test_unknown_or_malformed_files_are_rejected(client, tenant, aircraft_id, content, expected, db_session, settings):
    from app.flights.tables import FlightFile

    response = upload(client, tenant, aircraft_id, content)
    assert response.status_code == expected, response.text
    assert response.headers["content-type"] == "application/problem+json"
    assert count(db_session, FlightFile) == 0
    assert staging_leftovers(settings) == []
    assert not any(p.is_file() for p in settings.resolved_storage_dir.rglob("*"))


def hostile_hdf5(tmp_path, kind: str) -> bytes:
    """HDF5 files that once got a 500 (wrong object types) or could expand without bound (gzip of zeros)."""
    import h5py

    path = tmp_path / f"{kind}.h5"
    with h5py.File(path, "w") as f:
        if kind == "series-is-a-dataset":
            f.create_dataset("series", data=[1, 2, 3])
        elif kind == "frequency-is-an-array":
            g = f.create_group("series/Pitch")
            g.create_dataset("data", data=[1.0, 2.0])
            g.attrs["frequency"] = [4.0, 8.0]
        else:  # a 4e6-sample parameter in a ~100 kB file
            g = f.create_group("series/Zeros")
            g.create_dataset("data", data=np.zeros(4_000_000), chunks=(1 << 18,), compression="gzip")
            g.attrs.update({"frequency": 8.0, "units": "g"})
    return path.read_bytes()


@pytest.mark.usefixtures("publish_to_test_broker")
@pytest.mark.parametrize("kind", ["series-is-a-dataset", "frequency-is-an-array", "expands-past-the-limit"])
def test_hostile_hdf5_is_a_422_not_a_500(
    client, tenant, aircraft_id, reconfigure, settings, db_session, kind, tmp_path
):
    from app.flights.tables import FlightFile

    reconfigure(max_flight_samples=1_000_000)
    content = hostile_hdf5(tmp_path, kind)
    assert len(content) < 200_000
    response = upload(client, tenant, aircraft_id, content)
    assert response.status_code == 422, response.text
    assert response.headers["content-type"] == "application/problem+json"
    assert count(db_session, FlightFile) == 0


def test_upload_must_be_multipart_with_a_file_part(client, tenant, aircraft_id, csv_bytes):
    path = f"/v1/aircraft/{aircraft_id}/flights"
    raw = client.post(path, content=csv_bytes, headers={**tenant.headers, "Content-Type": "text/csv"})
    assert raw.status_code == 415
    no_file = client.post(path, data={"note": "x"}, files={"other": ("a", b"b")}, headers=tenant.headers)
    assert no_file.status_code == 422
    broken = client.post(
        path,
        content=b"--zz\r\nnonsense",
        headers={**tenant.headers, "Content-Type": "multipart/form-data; boundary=zz"},
    )
    assert broken.status_code in (400, 422)
    assert broken.headers["content-type"] == "application/problem+json"


def test_broker_outage_keeps_the_upload_queued(
    client, tenant, aircraft_id, csv_bytes, reconfigure, tmp_path, db_session
):
    from app.processing.queue import use_broker
    from app.processing.tables import ProcessingJob

    settings = reconfigure(redis_url=f"redis+socket://{tmp_path}/no-broker.sock")
    use_broker(settings.broker_url)
    response = upload(client, tenant, aircraft_id, csv_bytes)
    assert response.status_code == 202
    job = db_session.scalars(select(ProcessingJob)).one()
    assert job.status == "queued" and job.attempts == 0


@pytest.mark.usefixtures("publish_to_test_broker")
def test_flights_are_tenant_isolated_and_scoped(client, tenant, other_tenant, tenant_factory, aircraft_id, csv_bytes):
    flight_id = upload(client, tenant, aircraft_id, csv_bytes).json()["flight_id"]
    assert client.get(f"/v1/flights/{flight_id}", headers=other_tenant.headers).status_code == 404
    assert client.get("/v1/flights", headers=other_tenant.headers).json()["total"] == 0
    assert upload(client, other_tenant, aircraft_id, csv_bytes).status_code == 404  # not their aircraft
    theirs = client.post(
        "/v1/aircraft",
        json={"registration": "D-AGLA", "msn": "1", "aircraft_type": "A320"},
        headers=other_tenant.headers,
    ).json()["id"]
    own = upload(client, other_tenant, theirs, csv_bytes)  # same bytes, other operator: a flight of their own
    assert own.status_code == 202 and own.json()["flight_id"] != flight_id
    reader = tenant_factory(scopes=("read",))
    assert upload(client, reader, aircraft_id, csv_bytes).status_code == 403
    assert client.get("/v1/flights", headers=tenant_factory(scopes=("upload",)).headers).status_code == 403
    assert client.post(f"/v1/aircraft/{aircraft_id}/flights", files={"file": ("f", csv_bytes)}).status_code == 401


@pytest.mark.usefixtures("publish_to_test_broker")
def test_flight_list_filters(client, tenant, aircraft_id, tmp_path):
    for seed in range(3):
        path = tmp_path / f"{seed}.csv"
        write_csv(qar_flight(seed), path)
        assert upload(client, tenant, aircraft_id, path.read_bytes()).status_code == 202
    page = client.get("/v1/flights", params={"aircraft_id": aircraft_id, "limit": 2}, headers=tenant.headers).json()
    assert page["total"] == 3 and len(page["items"]) == 2 and page["next"]
    assert client.get("/v1/flights", params={"status": "processed"}, headers=tenant.headers).json()["total"] == 0
    assert client.get("/v1/flights", params={"status": "done"}, headers=tenant.headers).status_code == 422


def test_staging_streams_in_bounded_memory(tmp_path):
    """An 8 MiB upload passes through staging with far less than 8 MiB allocated at any time."""
    from app.flights.staging import stage_upload

    boundary = "b0undary"
    payload = np.random.default_rng(0).bytes(8 * 1024 * 1024)
    head = f'--{boundary}\r\nContent-Disposition: form-data; name="file"; filename="big\x07.h5"\r\n\r\n'.encode()
    tail = f"\r\n--{boundary}--\r\n".encode()
    chunk = 64 * 1024

    async def body():
        yield head
        for i in range(0, len(payload), chunk):
            yield payload[i : i + chunk]
        yield tail

    tracemalloc.start()
    staged = asyncio.run(
        stage_upload(body(), f"multipart/form-data; boundary={boundary}", None, tmp_path, limit=len(payload))
    )
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert staged.sha256 == hashlib.sha256(payload).hexdigest() and staged.size_bytes == len(payload)
    assert staged.path.read_bytes() == payload and staged.original_filename == "big.h5"  # control character dropped
    assert peak < 1024 * 1024


@pytest.mark.parametrize("cut", ["half-file", "no-closing-boundary"])
def test_multipart_body_without_its_closing_boundary_stores_nothing(
    client, tenant, aircraft_id, csv_bytes, db_session, settings, cut
):
    from app.flights.tables import Flight

    boundary = "gearlifeboundary"
    head = f'--{boundary}\r\nContent-Disposition: form-data; name="file"; filename="f.csv"\r\n\r\n'.encode()
    body = head + csv_bytes[: len(csv_bytes) // 2] if cut == "half-file" else head + csv_bytes + b"\r\n"
    response = client.post(
        f"/v1/aircraft/{aircraft_id}/flights",
        content=body,
        headers={**tenant.headers, "Content-Type": f"multipart/form-data; boundary={boundary}"},
    )
    assert response.status_code == 400, response.text
    assert response.json()["type"].endswith("malformed-multipart")
    assert count(db_session, Flight) == 0
    assert staging_leftovers(settings) == []


@pytest.mark.usefixtures("publish_to_test_broker")
@pytest.mark.parametrize("name", sorted(refused_corpus(Path("victim.h5"))))
def test_hostile_hdf5_corpus_is_refused_before_anything_is_stored(
    client, tenant, aircraft_id, settings, db_session, tmp_path, name
):
    """External/soft links, external storage, virtual datasets, plugin filters, references, bombs,
    non-finite timing and unstorable start times: 422 problem JSON, no file, no flight, nothing staged."""
    from app.flights.tables import Flight, FlightFile

    victim = write_victim(tmp_path / "victim.h5")
    builder, message = refused_corpus(victim)[name]
    response = upload(client, tenant, aircraft_id, build(tmp_path / f"{name}.h5", builder, victim), "f.hdf5")
    assert response.status_code == 422, response.text
    assert response.headers["content-type"] == "application/problem+json"
    body = response.json()
    assert message in body["detail"] and "Victim" not in body["detail"] and str(tmp_path) not in body["detail"]
    assert count(db_session, FlightFile) == 0 and count(db_session, Flight) == 0
    assert staging_leftovers(settings) == []
    assert not any(p.is_file() for p in settings.resolved_storage_dir.rglob("*"))


@pytest.mark.usefixtures("publish_to_test_broker")
def test_fda_file_gzip_compressed_is_accepted_and_stored_compressed(client, tenant, aircraft_id, settings, tmp_path):
    from tests.fda_files import gzip_file, write_fda_touchdown

    packed = gzip_file(write_fda_touchdown(tmp_path / "touchdown.hdf5", tail_number="D-AGLA")).read_bytes()
    response = upload(client, tenant, aircraft_id, packed, "touchdown.hdf5.gz", "application/gzip")
    assert response.status_code == 202, response.text
    status = client.get(response.json()["status_url"], headers=tenant.headers).json()
    assert status["file"]["detected_format"] == "hdf5.gz"
    stored = list(settings.resolved_storage_dir.rglob("*.h5.gz"))
    assert len(stored) == 1 and stored[0].read_bytes() == packed
    assert staging_leftovers(settings) == []


@pytest.mark.usefixtures("publish_to_test_broker")
@pytest.mark.parametrize("case", ["unknown-unit", "wrong-quantity", "unmappable-gear", "gzip-bomb"])
def test_fda_files_the_observer_could_not_use_are_422(
    client, tenant, aircraft_id, settings, db_session, reconfigure, tmp_path, case
):
    from app.flights.tables import FlightFile
    from tests.fda_files import gzip_file, write_fda_touchdown

    path = tmp_path / "f.hdf5"
    if case == "unknown-unit":
        write_fda_touchdown(path, accel_units="furlong", tail_number="D-AGLA")
    elif case == "wrong-quantity":
        write_fda_touchdown(path, accel_units="deg", tail_number="D-AGLA")
    elif case == "unmappable-gear":
        write_fda_touchdown(path, gear_right_mapping={0: "Up", 1: "Down"}, tail_number="D-AGLA")
    else:
        reconfigure(max_decompressed_bytes=10_000)
        path = gzip_file(write_fda_touchdown(path, tail_number="D-AGLA"))
    response = upload(client, tenant, aircraft_id, path.read_bytes(), path.name)
    assert response.status_code == 422, response.text
    assert response.headers["content-type"] == "application/problem+json"
    assert count(db_session, FlightFile) == 0 and staging_leftovers(settings) == []


@pytest.mark.usefixtures("publish_to_test_broker")
def test_a_failed_flight_is_processed_again_when_its_file_is_sent_again(
    client, tenant, aircraft_id, hdf5_bytes, db_session
):
    from sqlalchemy import update

    from app.flights.tables import Flight, FlightFile
    from app.processing.tables import ProcessingJob

    first = upload(client, tenant, aircraft_id, hdf5_bytes, "f.h5")
    flight_id = first.json()["flight_id"]
    # as an earlier reader left it: the flight failed, its job is final, its file stored before the check's mark
    db_session.execute(update(FlightFile).values(structure_check_version=None))
    db_session.execute(update(Flight).where(Flight.id == flight_id).values(status="failed", error="old reader bug"))
    db_session.execute(
        update(ProcessingJob)
        .where(ProcessingJob.flight_id == flight_id)
        .values(status="failed", error="old reader bug")
    )
    db_session.commit()
    again = upload(client, tenant, aircraft_id, hdf5_bytes, "f.h5")
    assert again.status_code == 202, again.text
    assert again.json()["flight_id"] == flight_id and again.json()["status"] == "received"
    status = client.get(again.json()["status_url"], headers=tenant.headers).json()
    assert status["error"] is None and [j["status"] for j in status["jobs"]] == ["queued"]
    db_session.expire_all()
    assert db_session.scalars(select(FlightFile)).one().structure_check_version == STRUCTURE_CHECK_VERSION
    assert upload(client, tenant, aircraft_id, hdf5_bytes, "f.h5").status_code == 200  # not failed: a duplicate


@pytest.mark.usefixtures("publish_to_test_broker")
def test_fdm_export_csv_and_parquet_are_accepted(client, tenant, aircraft_id, tmp_path):
    from models.flight_data import write_parquet

    export = b"Time [s],Acceleration Normal [g],Pitch [deg]\n0.0,1.0,2.0\n0.126,1.01,\n0.249,1.02,2.1\n0.374,1.0,\n"
    response = upload(client, tenant, aircraft_id, export, "export.csv")
    assert response.status_code == 202, response.text
    write_parquet(qar_flight(3), tmp_path / "f.parquet")
    response = upload(client, tenant, aircraft_id, (tmp_path / "f.parquet").read_bytes(), "f.parquet")
    assert response.status_code == 202, response.text
    status = client.get(response.json()["status_url"], headers=tenant.headers).json()
    assert status["file"]["detected_format"] == "parquet"


@pytest.mark.parametrize("ahead", [timedelta(minutes=1), timedelta(minutes=10)])
def test_a_recording_starting_more_than_the_clock_skew_in_the_future_is_422(
    client, tenant, aircraft_id, db_session, settings, tmp_path, ahead
):
    """The README's upload errors: a recording that starts more than 5 minutes ahead of the server's clock is 422
    (a recorder clock set wrong), one within the skew is accepted."""
    from app.db import utcnow
    from app.fleet.schemas import CLOCK_SKEW
    from app.flights.tables import FlightFile

    flight = qar_flight(2)
    flight.attributes["start_timestamp"] = (utcnow() + ahead).timestamp()
    path = tmp_path / "ahead.h5"
    write_hdf5(flight, path)
    response = upload(client, tenant, aircraft_id, path.read_bytes(), path.name, "application/x-hdf5")
    if ahead > CLOCK_SKEW:
        assert response.status_code == 422, response.text
        assert response.headers["content-type"] == "application/problem+json"
        assert "starts in the future" in response.json()["detail"]
        assert count(db_session, FlightFile) == 0 and staging_leftovers(settings) == []
    else:
        assert response.status_code == 202, response.text
