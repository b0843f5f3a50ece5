"""Abuse limits: per-key rate limit and concurrent uploads, per-operator storage quota, free-disk reserve;
a stored file whose rows were not committed, and partial uploads of a dead process, are cleaned up."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from tests.e2e.helpers import qar_file

AIRCRAFT = {"registration": "D-AGLA", "msn": "1", "aircraft_type": "A320"}


@pytest.fixture
def aircraft_id(client, tenant) -> int:
    return client.post("/v1/aircraft", json=AIRCRAFT, headers=tenant.headers).json()["id"]


def send(client, tenant, aircraft_id: int, path: Path):
    with path.open("rb") as fh:
        return client.post(
            f"/v1/aircraft/{aircraft_id}/flights", headers=tenant.headers, files={"file": (path.name, fh)}
        )


def stored_files(settings) -> list[Path]:
    root = settings.resolved_storage_dir
    return [p for p in root.rglob("*") if p.is_file()] if root.exists() else []


def test_a_key_over_its_rate_limit_gets_429(client, tenant, other_tenant, reconfigure) -> None:
    reconfigure(rate_limit_per_minute=3)
    if time.time() % 60 > 50:  # keep the four requests inside one fixed window
        time.sleep(61 - time.time() % 60)
    assert [client.get("/v1/aircraft", headers=tenant.headers).status_code for _ in range(3)] == [200] * 3
    refused = client.get("/v1/aircraft", headers=tenant.headers)
    assert refused.status_code == 429 and refused.json()["type"].endswith("/rate-limited")
    assert 1 <= int(refused.headers["Retry-After"]) <= 60
    assert client.get("/v1/aircraft", headers=other_tenant.headers).status_code == 200  # counted per key


def test_concurrent_uploads_per_key_are_capped(client, tenant, aircraft_id, settings, reconfigure, tmp_path) -> None:
    from anyio.from_thread import start_blocking_portal

    from app.auth.service import authenticate
    from app.db import get_sessionmaker
    from app.throttle import upload_slot

    settings = reconfigure(max_concurrent_uploads_per_key=1)
    with get_sessionmaker()() as session:
        key_prefix = authenticate(session, tenant.key).key_prefix
    with (
        start_blocking_portal() as portal,
        portal.wrap_async_context_manager(upload_slot(settings.broker_url, key_prefix, 1)),  # another upload streams
    ):
        refused = send(client, tenant, aircraft_id, qar_file(tmp_path))
        assert refused.status_code == 429 and refused.json()["max_concurrent_uploads"] == 1
    assert send(client, tenant, aircraft_id, qar_file(tmp_path)).status_code == 202  # the slot was released


def test_the_operator_storage_quota_is_enforced(
    client, tenant, other_tenant, aircraft_id, reconfigure, tmp_path
) -> None:
    first = qar_file(tmp_path, seed=1)
    settings = reconfigure(storage_quota_bytes=first.stat().st_size + 100)
    assert send(client, tenant, aircraft_id, first).status_code == 202
    refused = send(client, tenant, aircraft_id, qar_file(tmp_path, seed=2))
    assert refused.status_code == 507 and refused.json()["type"].endswith("/storage-quota-exceeded")
    assert len(stored_files(settings)) == 1  # only the first file, no partial upload left
    other = client.post("/v1/aircraft", json=AIRCRAFT, headers=other_tenant.headers).json()["id"]
    assert send(client, other_tenant, other, qar_file(tmp_path, seed=2)).status_code == 202  # per operator


def test_uploads_stop_before_the_disk_reserve(client, tenant, aircraft_id, reconfigure, tmp_path) -> None:
    settings = reconfigure(min_free_disk_bytes=2**62)
    refused = send(client, tenant, aircraft_id, qar_file(tmp_path))
    assert refused.status_code == 507 and refused.json()["type"].endswith("/storage-full")
    assert "Retry-After" in refused.headers
    assert stored_files(settings) == []


def test_a_file_whose_rows_were_not_committed_is_removed(
    client, tenant, aircraft_id, settings, monkeypatch, tmp_path
) -> None:
    from sqlalchemy.exc import OperationalError
    from sqlalchemy.orm import Session

    from app.flights import service

    real_commit = Session.commit

    def failing_commit(session: Session) -> None:
        if any(isinstance(row, service.FlightFile) for row in session.new | set(session.identity_map.values())):
            raise OperationalError("COMMIT", {}, Exception("disk I/O error"))
        real_commit(session)

    monkeypatch.setattr(Session, "commit", failing_commit)
    failed = send(client, tenant, aircraft_id, qar_file(tmp_path))
    assert failed.status_code == 500
    assert stored_files(settings) == []
    monkeypatch.setattr(Session, "commit", real_commit)
    assert send(client, tenant, aircraft_id, qar_file(tmp_path)).status_code == 202
    assert len(stored_files(settings)) == 1


def test_partial_uploads_of_a_dead_process_are_swept_at_start(settings) -> None:
    from fastapi.testclient import TestClient

    from app.flights.service import staging_dir
    from app.main import create_app

    staging = staging_dir(settings.resolved_storage_dir)
    staging.mkdir(parents=True)
    stale, live = staging / "upload-dead.part", staging / "upload-live.part"
    stale.write_bytes(b"x" * 100)
    live.write_bytes(b"y")
    an_hour_ago = time.time() - 3600
    os.utime(stale, (an_hour_ago, an_hour_ago))
    with TestClient(create_app()) as client:
        assert client.get("/health/live").status_code == 200
        deadline = time.monotonic() + 5
        while stale.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
    assert not stale.exists() and live.exists()
