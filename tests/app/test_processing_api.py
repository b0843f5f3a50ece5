"""Processing endpoints in-process: recompute and reprocess as jobs, job status, the fleet summary's order."""

from __future__ import annotations

from datetime import timedelta

from sqlalchemy import select

from app.db import get_sessionmaker
from app.processing.jobs import run_job
from app.processing.service import RECOMPUTE_STEPS
from app.processing.tables import RECOMPUTE_FATIGUE, ProcessingJob
from tests.app.test_processing_fatigue import T0, Fleet


def recompute_jobs(session) -> list[ProcessingJob]:
    session.expire_all()
    return list(session.scalars(select(ProcessingJob).where(ProcessingJob.kind == RECOMPUTE_FATIGUE)).all())


def install_entry(fleet: Fleet) -> dict:
    """A log-card entry (request body) fitting a component at MLG-L of the fleet's aircraft the day before T0."""
    return {
        "event": "install",
        "aircraft_id": fleet.aircraft.id,
        "position": "MLG-L",
        "performed_at": (T0 - timedelta(days=1)).isoformat(),
        "aircraft_cycles": 0,
    }


def test_a_log_card_entry_queues_a_recompute_that_brings_the_component_up_to_date(
    client, tenant, settings, db_session
) -> None:
    fleet = Fleet(db_session, tenant.operator_id, settings.resolved_storage_dir)
    gear = fleet.component("S1")
    for i in range(2):
        fleet.landing(i)
    entry = install_entry(fleet)
    client.post(f"/v1/components/{gear.id}/log-card", json=entry, headers=tenant.headers).raise_for_status()
    (job,) = recompute_jobs(db_session)
    assert (job.component_id, job.status) == (gear.id, "queued")  # no broker consumer here: it waits
    assert run_job(get_sessionmaker(), RECOMPUTE_STEPS, job.id, "t-1") == "succeeded"
    body = client.get(f"/v1/components/{gear.id}/fatigue", headers=tenant.headers).json()
    assert body["fatigue"]["flight_cycles"] == 2 and body["installed"]["position"] == "MLG-L"
    status = client.get(f"/v1/processing-jobs/{job.id}", headers=tenant.headers).json()
    assert (status["kind"], status["status"]) == ("recompute_fatigue", "succeeded")


def test_admin_recompute_and_reprocess_are_jobs_of_the_operator_only(
    client, tenant, other_tenant, settings, db_session
) -> None:
    fleet = Fleet(db_session, tenant.operator_id, settings.resolved_storage_dir)
    gear = fleet.component("S1")
    landing = fleet.landing(0)
    accepted = client.post("/v1/admin/recompute", headers=tenant.headers)
    assert accepted.status_code == 202, accepted.text
    assert (
        accepted.json()["job"]["component_id"] is None and accepted.headers["Location"] == accepted.json()["status_url"]
    )
    again = client.post("/v1/admin/recompute", headers=tenant.headers).json()
    assert again["job"]["id"] == accepted.json()["job"]["id"]  # still queued: the same job
    assert client.post(f"/v1/admin/recompute?component_id={gear.id}", headers=other_tenant.headers).status_code == 404
    assert client.get(accepted.json()["status_url"], headers=other_tenant.headers).status_code == 404
    reprocess = client.post(f"/v1/flights/{landing.flight_id}/reprocess", headers=tenant.headers)
    assert reprocess.status_code == 202 and reprocess.json()["job"]["status"] == "queued"
    assert client.post(f"/v1/flights/{landing.flight_id}/reprocess", headers=tenant.headers).status_code == 200
    assert client.post(f"/v1/flights/{landing.flight_id}/reprocess", headers=other_tenant.headers).status_code == 404


def test_fleet_summary_lists_every_gear_sorted_with_empty_positions_last(client, tenant, settings, db_session) -> None:
    fleet = Fleet(db_session, tenant.operator_id, settings.resolved_storage_dir)
    gear = fleet.component("S1")
    fleet.entry(gear, "install", T0 - timedelta(days=1), 0)
    fleet.landing(0)
    fleet.sync(gear)
    page = client.get("/v1/fleet/gears", params={"limit": 2}, headers=tenant.headers).json()
    assert page["total"] == 3 and page["next"] is not None
    first = page["items"][0]
    assert (first["position"], first["component_id"], first["fatigue"]["flight_cycles"]) == ("MLG-L", gear.id, 1)
    assert page["items"][1]["component_id"] is None  # nothing fitted: sorted after, no fatigue
    only = client.get("/v1/fleet/gears", params={"position": "MLG-L", "sort": "registration"}, headers=tenant.headers)
    assert [g["position"] for g in only.json()["items"]] == ["MLG-L"]
    gear_view = client.get(f"/v1/aircraft/{fleet.aircraft.id}/gears/MLG-R/fatigue", headers=tenant.headers).json()
    assert gear_view["component_id"] is None and gear_view["fatigue"] is None


def test_a_log_card_entry_is_committed_with_its_recompute_jobs_or_not_at_all(
    client, tenant, settings, db_session, monkeypatch
) -> None:
    """The entry and the recomputes it needs are one transaction: if queueing them fails (the process dies, the
    database errs), no entry stands without them (the component's fatigue would keep the old attribution)."""
    from app.fleet.tables import LogCardEntry
    from app.processing import service

    fleet = Fleet(db_session, tenant.operator_id, settings.resolved_storage_dir)
    gear = fleet.component("S1")
    entry = install_entry(fleet)

    def fail(*_args):
        raise RuntimeError("queueing failed")

    queue_recompute = service.queue_recompute
    monkeypatch.setattr(service, "queue_recompute", fail)
    failed = client.post(f"/v1/components/{gear.id}/log-card", json=entry, headers=tenant.headers)
    assert failed.status_code == 500 and failed.headers["content-type"] == "application/problem+json"
    db_session.expire_all()
    assert db_session.scalars(select(LogCardEntry)).all() == [] and recompute_jobs(db_session) == []
    monkeypatch.setattr(service, "queue_recompute", queue_recompute)
    client.post(f"/v1/components/{gear.id}/log-card", json=entry, headers=tenant.headers).raise_for_status()
    assert len(recompute_jobs(db_session)) == 1 and len(db_session.scalars(select(LogCardEntry)).all()) == 1
