"""A failed upload removes the file it stored, never the same content another upload stored meanwhile."""

from __future__ import annotations

import hashlib
import os
import threading

from sqlalchemy import select
from sqlalchemy.exc import OperationalError

from app.db import get_sessionmaker
from app.fleet.service import RegistrationHistory
from app.flights import service
from app.flights.staging import StagedFile
from app.flights.tables import FlightFile
from models.flight_data import write_csv
from tests.app.test_upload import qar_flight


def test_a_concurrent_upload_of_the_same_file_keeps_its_stored_file(settings, tenant, client, tmp_path, monkeypatch):
    """Upload A's commit fails; while A decides its file is unreferenced, upload B of the same content moves
    its own file into place and commits. Before the directory lock, A then removed B's file (it had seen its
    own inode just before B replaced it): B's flight pointed at nothing."""
    aircraft = client.post(
        "/v1/aircraft", json={"registration": "D-AGLA", "msn": "1", "aircraft_type": "A320"}, headers=tenant.headers
    ).json()["id"]
    write_csv(qar_flight(), tmp_path / "f.csv")
    content = (tmp_path / "f.csv").read_bytes()
    digest = hashlib.sha256(content).hexdigest()
    target = settings.resolved_storage_dir / service.storage_path(tenant.operator_id, digest, "csv")
    staging = service.staging_dir(settings.resolved_storage_dir)
    staging.mkdir(parents=True, exist_ok=True)

    def staged(name: str) -> StagedFile:
        (staging / name).write_bytes(content)
        return StagedFile(staging / name, digest, len(content), content[:64], "f.csv", "text/csv")

    def register(session, upload: StagedFile):
        return service.register_upload(
            session, tenant.operator_id, aircraft, RegistrationHistory("D-AGLA"), None, upload,
            settings.resolved_storage_dir, service.read_limits(settings),
        )  # fmt: skip

    b_done, b_result = threading.Event(), []

    def upload_b() -> None:
        with get_sessionmaker()() as session:
            b_result.append(register(session, staged("upload-b.part")))
        b_done.set()

    real_stat, a_thread, a_stats = os.stat, threading.current_thread(), []

    def stat(path, *args, **kwargs):
        result = real_stat(path, *args, **kwargs)
        if threading.current_thread() is a_thread and str(path) == str(target):
            a_stats.append(result)
            if len(a_stats) == 2:  # A's check of its own file, before removing it: B uploads now
                threading.Thread(target=upload_b).start()
                b_done.wait(timeout=3.0)
        return result

    monkeypatch.setattr(service.os, "stat", stat)
    with get_sessionmaker()() as session:
        real_commit = session.commit

        def failing_commit() -> None:
            if any(isinstance(row, FlightFile) for row in [*session.new, *session.identity_map.values()]):
                raise OperationalError("COMMIT", {}, Exception("disk I/O error"))
            real_commit()

        session.commit = failing_commit
        try:
            register(session, staged("upload-a.part"))
            raise AssertionError("upload A should have failed")
        except OperationalError:
            pass
    assert b_done.wait(timeout=30.0) and len(a_stats) == 2
    flight, job = b_result[0]
    assert job is not None
    with get_sessionmaker()() as session:
        row = session.scalars(select(FlightFile).where(FlightFile.sha256 == digest)).one()
    assert (settings.resolved_storage_dir / row.storage_path).read_bytes() == content
    assert target.read_bytes() == content
